"""The ``uav-coop`` command line: the top floor, above the environment, the baselines and
the training code it drives (``main.main``)."""
