# Ray cluster launcher config for drill_env on machines you already have (on-premise, SSH access from this one).
#
#   1. edit head_ip, worker_ips, ssh_user (and ssh_private_key) below;
#   2. from the root of this checkout:   ray up training/cluster.yaml
#      (syncs this checkout to ~/drill_env on every node, installs it with the `ray` extra, starts Ray);
#   3. run on the cluster, e.g.
#        ray exec training/cluster.yaml "cd ~/drill_env && ~/venv/bin/python -m training.rllib \
#            --num-env-runners 8 --num-envs-per-env-runner 16 --timesteps 2000000 --out runs/rllib --address auto"
#        ray exec training/cluster.yaml "cd ~/drill_env && ~/venv/bin/drill-env evaluate --ray auto --out runs/eval"
#   4. fetch the results (the run folders are written on the head node):
#        ray rsync-down training/cluster.yaml ~/drill_env/runs ./runs
#   5. ray down training/cluster.yaml
#
# Every node needs the same Python (>= 3.10), this package with the `ray` extra (Ray, RLlib, Tune, SB3, torch) and
# the same Ray version; setup_commands below install them (CPU torch wheel first: the PyPI one is the CUDA build).
# Tune trials write their training run folders on the node they ran on: give `training.tune --out` a folder that
# every node mounts at the same path (NFS), or a single-node search keeps everything on the head.
cluster_name: drill-env

provider:
  type: local
  head_ip: 192.0.2.10          # EDIT: the head node
  worker_ips: [192.0.2.11, 192.0.2.12]   # EDIT: the worker nodes

auth:
  ssh_user: ubuntu             # EDIT
  # ssh_private_key: ~/.ssh/id_ed25519

# a fixed set of machines: as many workers as worker_ips, none launched or removed
min_workers: 2
max_workers: 2
upscaling_speed: 1.0
idle_timeout_minutes: 5

# this checkout, on every node; not the local run folders, virtual env or caches
file_mounts:
  "~/drill_env": "."
rsync_exclude:
  - "runs"
  - ".venv"
  - ".git"
  - "**/__pycache__"
  - "build"

setup_commands:
  - test -d ~/venv || python3 -m venv ~/venv
  - ~/venv/bin/pip install --quiet --upgrade pip
  - ~/venv/bin/pip install --quiet --index-url https://download.pytorch.org/whl/cpu torch
  - ~/venv/bin/pip install --quiet -e "$HOME/drill_env[ray]"

head_start_ray_commands:
  - ~/venv/bin/ray stop
  - ulimit -n 65536; ~/venv/bin/ray start --head --port=6379 --autoscaling-config=~/ray_bootstrap_config.yaml

worker_start_ray_commands:
  - ~/venv/bin/ray stop
  - ulimit -n 65536; ~/venv/bin/ray start --address=$RAY_HEAD_IP:6379
