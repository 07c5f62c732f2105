#!/usr/bin/env bash
# Leave-one-set-out check of the finger counter's free parameters (docs/gesture.md, "Method"): every
# combination of a small grid is run with `twinrig validate` on each shared real hand set; the script then
# prints, for each set, the best combination chosen on the other set and its rate on this one, and the
# combinations that are best on both at once. Needs a built tree (build/default/twinrig) and ../shared/real.
#   scripts/gesture_loso.sh [OUT.tsv]        # about 10 minutes on 2 cores
set -euo pipefail
cd "$(dirname "$0")/.."
twinrig=build/default/twinrig
real=../shared/real
sets=(hands_plain_wall hands_many_people)
out=${1:-renders/validate/gesture_loso.tsv}
for s in "${sets[@]}"; do
  if [[ ! -f $real/$s/labels.csv ]]; then echo "gesture_loso: $real/$s is absent: nothing to choose on" >&2; exit 2; fi
done
[[ -x $twinrig ]] || { echo "gesture_loso: $twinrig is not built (scripts/run-tests.sh builds it)" >&2; exit 2; }
mkdir -p "$(dirname "$out")"
rate() {  # correct/total of one set under the given --set options
  "$twinrig" validate "$real/$1" --task gestures --scenario scenarios/gesture_counting.yaml --out "$(mktemp -d)" "${@:2}" |
    awk '$1 == "all" { print $2; exit }'
}
printf 'skin_gate\tsplit_min_tip\tfinger_min_protrusion\tdilation_factor\t%s\t%s\n' "${sets[@]}" >"$out"
for gate in 9 16 25; do
  for tip in 0.4 0.6 0.8; do
    for prot in 0.8 1.0 1.2 1.5; do
      for df in 1.0 1.15 1.3; do
        row="$gate\t$tip\t$prot\t$df"
        for s in "${sets[@]}"; do
          row+="\t$(rate "$s" --set task.perception.skin_gate=$gate --set task.perception.split_min_tip=$tip \
            --set task.perception.finger_min_protrusion=$prot --set task.perception.dilation_factor=$df)"
        done
        printf "$row\n" >>"$out"
      done
    done
  done
done
# Rates as fractions; chosen on one set (best there, ties kept), measured on the other.
awk -F'\t' -v a="${sets[0]}" -v b="${sets[1]}" '
  NR == 1 { next }
  { split($5, x, "/"); split($6, y, "/"); ra[NR] = x[1] / x[2]; rb[NR] = y[1] / y[2]; p[NR] = $1 " " $2 " " $3 " " $4
    if (ra[NR] > besta) besta = ra[NR]; if (rb[NR] > bestb) bestb = rb[NR]; m = ra[NR] < rb[NR] ? ra[NR] : rb[NR]; if (m > bestm) bestm = m }
  END {
    printf "grid: skin_gate split_min_tip finger_min_protrusion dilation_factor\n"
    for (i in p) if (ra[i] == besta) { n++; s += rb[i]; if (!lo || rb[i] < lo) lo = rb[i]; if (rb[i] > hi) hi = rb[i] }
    printf "chosen on %s (%.1f %%, %d ties): %s %.1f-%.1f %%\n", a, 100 * besta, n, b, 100 * lo, 100 * hi
    n = 0; lo = 0; hi = 0
    for (i in p) if (rb[i] == bestb) { n++; if (!lo || ra[i] < lo) lo = ra[i]; if (ra[i] > hi) hi = ra[i] }
    printf "chosen on %s (%.1f %%, %d ties): %s %.1f-%.1f %%\n", b, 100 * bestb, n, a, 100 * lo, 100 * hi
    for (i in p) { m = ra[i] < rb[i] ? ra[i] : rb[i]; if (m == bestm) printf "best on both (min %.1f %%): %s -> %.1f / %.1f %%\n", 100 * bestm, p[i], 100 * ra[i], 100 * rb[i] }
  }' "$out"
echo "table -> $out"
