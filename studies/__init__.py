"""The studies behind the published results: each script regenerates its own folder of
``docs/results/`` (``studies/README.md`` lists them), and the long reliability checks (soak,
extremes sweep) whose reduced versions run in the tests."""
