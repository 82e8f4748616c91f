# Sourced by the bench_*.sh scripts that compare settings of one command by running them in turn.
#   alternate_rounds ROUNDS NAME RUN VARIANT...
# calls `RUN VARIANT ROUND` for each round and, within it, each variant in turn (so that the
# machine's load falls on all alike); RUN prints "RATE NOTE" (samples/s, then whatever to show
# beside it). Prints a line per run, then each variant's mean rate and its ratio to the first's.
alternate_rounds() {
  local rounds=$1 name=$2 run=$3
  shift 3
  local variants=("$@") round variant rate note line
  local -A total
  for round in $(seq 1 "$rounds"); do
    for variant in "${variants[@]}"; do
      read -r rate note < <("$run" "$variant" "$round")
      printf '  round %d  %s=%-6s  %7.2f samples/s  %s\n' "$round" "$name" "$variant" "$rate" "$note"
      total[$variant]=$(awk -v a="${total[$variant]:-0}" -v b="$rate" 'BEGIN { print a + b }')
    done
  done
  line="mean:"
  for variant in "${variants[@]}"; do
    line+=$(awk -v v="$name=$variant" -v t="${total[$variant]}" -v b="${total[${variants[0]}]}" \
      -v r="$rounds" -v base="${variants[0]}" \
      'BEGIN { printf " %s %.2f samples/s (%.2fx %s);", v, t / r, t / b, base }')
  done
  echo "${line%;}"
}
