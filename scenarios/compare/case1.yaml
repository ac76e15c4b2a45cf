# Issue 25: the paper's Case 1 admissible basin (scenarios/sweeps/case1_basin.yaml: the same
# seeded follower perturbations) with the leader's law swapped. The leader starts on its
# circle, tangent, where every entrant's leader law is at its equilibrium: differences come
# from the followers' reaction to each leader law (the followers are the paper's in all).
# cyclic_pursuit is not an entrant: it needs the pursuit cycle i -> i+1, which Case 1's
# nearest-neighbour graph is not (docs/laws.md). 56 samples: two per cell of the design.
# Each entrant runs once more with the collision-cone barrier filter (docs/safety.md) around
# every agent's law, its default settings: the rows paper+cbf, gvf_circle+cbf, lgvf+cbf.
description: Case 1 admissible basin, leader law swapped (paper, gvf_circle, lgvf)
sweep: ../sweeps/case1_basin.yaml
samples: 56
entrants:
  - {name: paper, description: "the paper's leader law (Theorem thm:leader_guidance)"}
  - name: gvf_circle
    description: Kapitanyuk et al.'s guiding vector field for the leader
    set: {"agents[0].law": gvf_circle}
  - name: lgvf
    description: the Lyapunov guidance vector field for the leader
    set: {"agents[0].law": lgvf}
safety:
  - {filter: cbf}
