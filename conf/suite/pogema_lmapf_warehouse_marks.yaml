# POGEMA's warehouse, lifelong, on the episodes its published rows were measured on: robots
# start on the map's '$' cells (192, the track's largest team) and get targets on its '@' cells
# only, drawn from the seed (tokf.suites.pogema.marked_tasks). POGEMA 1.4.0's own reading of the
# marks (pogema_lmapf_warehouse) gives tasks too long for the published throughput at 32 and 64
# robots: see docs/findings.md, "The warehouse's published rows".
#   tokf-evaluate suite=pogema_lmapf_warehouse_marks policy=rhcr suite.simulator=tokf
defaults:
  - pogema_lmapf_warehouse
  - _self_

name: pogema_lmapf_warehouse_marks
tasks: marks
