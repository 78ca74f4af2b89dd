# tokf-export: one robot's decision as a file that runs without tokf (checked equal first).
#   tokf-export policy=tokf_sage_k3_ctg format=torchscript      # torch.jit.load
#   tokf-export policy=tokf_sage_k3_ctg format=onnx             # ONNX Runtime; pip install -e '.[export]'
#   tokf-export policy=outputs/runs/cpu-tokf_sage-k3-ctg/policy.pt out_dir=outputs/export/mine
policy: ???          # a shipped model's name, or a checkpoint / policy.pt path
format: torchscript  # torchscript | onnx
out_dir: outputs/export
seed: 0              # the recorded rollout the file is checked on

hydra:
  job:
    chdir: false
  output_subdir: null
  run:
    dir: outputs/hydra/export/${now:%Y-%m-%d_%H-%M-%S}
  job_logging:
    handlers:
      console:
        stream: ext://sys.stderr
