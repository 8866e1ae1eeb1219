# Sourced by the round-three campaign scripts: run() is one resumable frontier on seeds
# 50000-50199 (200 runs per point) of scenario $1 with sweep $2 into folder $3. A bare
# preset name runs with the controllers' knobs as they were when these folders were made
# (docs/scenarios/PRESET-round2-defaults.toml; the defaults moved in issue 31).
scenario() { if [ -f "docs/scenarios/$1-round2-defaults.toml" ]; then
                 echo "docs/scenarios/$1-round2-defaults.toml"; else echo "$1"; fi; }
run() { setnmpc frontier --scenario "$(scenario "$1")" --sweep "$2" --runs 200 --seed 50000 \
            --out "$3" --workers "${WORKERS:-2}" "${@:4}"; }
