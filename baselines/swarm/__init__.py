"""The paper's swarm planners (Sec. 3.2): ``optimizer`` (the chaotic particle swarm,
batched over particles), ``policies`` (``PSOPolicy``, ``DubinsCPSOPolicy``) and their
compiled kernels (``_team_kernel``: the team's cost; ``_decision_kernel``: one decision
around the optimiser; ``_fast_team_kernel``: the fast variant)."""
