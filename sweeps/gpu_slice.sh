#!/usr/bin/env bash
# One slice of a sweep on a GPU machine that may be taken back at any time (a lease, a spot instance):
#   bash sweeps/gpu_slice.sh SWEEP_NAME SECONDS OUT_DIR
# Restores the sweep's runs committed under resources/runs/<SWEEP_NAME>/ (when logs/sweeps/<SWEEP_NAME>/ is absent),
# trains sweeps/<SWEEP_NAME>.yaml for SECONDS (SIGINT then saves every run's checkpoint), and packs each run's
# newest checkpoint, metrics.csv, params/, git/ and console log into OUT_DIR/<SWEEP_NAME>.tgz, which unpacks into
# resources/runs/<SWEEP_NAME>/ for the next machine to resume.
set -u
name=${1:?sweep name}; secs=${2:?seconds}; out=${3:?out dir}
mkdir -p "$out" logs/sweeps
if [[ -d resources/runs/$name && ! -d logs/sweeps/$name ]]; then cp -r "resources/runs/$name" "logs/sweeps/$name"; fi
timeout -s INT "$secs" python3 -m legged_manip.sweep "sweeps/$name.yaml" --no-aggregate > "$out/$name.log" 2>&1
echo "sweep exit status $?" >> "$out/$name.log"
cd "logs/sweeps/$name" || exit 1
files=()
for r in */; do
  r=${r%/}
  ck=$(ls -t "$r"/model_*.pt 2>/dev/null | head -1)
  for f in $ck "$r/metrics.csv" "$r/params" "$r/git" "$r/done" "$r.log"; do [[ -e $f ]] && files+=("$f"); done
done
[[ -e sweep.yaml ]] && files+=(sweep.yaml)
tar czf "$out/$name.tgz" "${files[@]}"
for r in */; do tail -n 3 "${r%/}.log" 2>/dev/null; done >> "$out/$name.log"
