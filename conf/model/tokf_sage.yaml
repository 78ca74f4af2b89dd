# TOKF-GraphSAGE (the seed paper): GraphSAGE whose first-hop messages are weighted by the
# learned theta_towards / theta_backwards. Keys are build_policy's arguments.
graph: tokf_sage
hops: 3
fov: 11                  # 2 * world.obs_radius + 1 (checked at start)
cnn_channels: [3, 32, 32, 64, 64, 128]   # Li et al.
knowledge_dim: 128
hidden_dim: 128
graph_out_dim: 7
num_samples: 5
eval_sampling: full      # full neighbourhood at evaluation; or sample
weighted_layers: first   # where the weighting applies: first | all | last
theta_towards: 0.5
theta_backwards: 0.5
head_hidden: []
attention_heads: 1       # graph=gat only (conf/model/gat.yaml)
# Two departures from SPEC §3's literal layer, both measured (README, "Models"): GraphSAGE's
# own self/neighbour split (as PyG's and DGL's SAGEConv), and no ReLU on the last layer's
# 7-d output (a ReLU there zeroes half of what the linear head reads).
root_weight: true
activate_last: false
seed: ${seed}
cost_to_go: ${world.cost_to_go}   # a 4th input channel, the cost-to-go (set by world.cost_to_go)
# A second communication round of the neighbours' tentative moves and where they stand
# (tokf.models.intent; issue 19): model.intent_round=true
intent_round: false
intent_dim: 64
