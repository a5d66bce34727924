task: widow_go1
preset: paper
device: cuda:0
run_name: ''
run_dir: logs/gpu/C
logs_dir: logs
plot: true
