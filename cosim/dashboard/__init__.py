"""The web dashboard of the job service (``slosh-cosim serve --http [HOST:]PORT``).

Modules: :mod:`runs` (what a page shows, read from run and sweep directories: summaries,
decimated signals, the tank cross-section over time, downloads), :mod:`app` (the Starlette
application: pages, JSON API, server-sent events, authentication), :mod:`server` (uvicorn in
a thread of the service's process). ``static/`` holds the page layout (``layout.html``), each
page's body (``pages/``), the login page, one script, one stylesheet and the vendored plotting
library (uPlot, MIT, ``uPlot.LICENSE``): nothing is loaded from the network.
"""
