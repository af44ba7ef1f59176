# The MMFL ablation: mmfl, mmfl-nofusion (no multimodal fusion) and pomo (no image encoder) on
# the 13 families x 30 instances, one inference pass each (greedy multi-start, x8 augmentation).
families: [all]
instances: 0-29
solvers: [mmfl, mmfl-nofusion, pomo]
seeds: [0]
tables: [table4_ablation, summary]
reports: [tables, mmfl]  # committed (`gtspbench rebuild`); mmfl: the learning curve (solvers/mmfl)
