#!/bin/sh
# Plots the CSV of bench_scaling (--csv FILE) as log-log wall time vs cells into
# docs/images/scaling.png (or OUT): one panel per shape (the CSV's `model` column, e.g. tower and
# scan), in one image; in each the total and the four largest stages at 1 and 2 threads.
#   scripts/plot_scaling.sh scaling.csv [OUT.png]
# Needs gnuplot (Debian: apt-get install -y gnuplot-nox).
set -eu
csv=${1:?usage: plot_scaling.sh SCALING.csv [OUT.png]}
out=${2:-docs/images/scaling.png}
command -v gnuplot >/dev/null || { echo "plot_scaling.sh: gnuplot not found (apt-get install -y gnuplot-nox)" >&2; exit 2; }
mkdir -p "$(dirname "$out")"
# Column numbers from the header, so the CSV may gain columns.
col() { head -1 "$csv" | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
cells=$(col cells); thr=$(col threads); total=$(col total_s); model=$(col model)
refine=$(col refine_s); voids=$(col voids_s); shell=$(col shell_s); solve=$(col solve_s)
[ -n "$cells" ] && [ -n "$thr" ] && [ -n "$total" ] || { echo "plot_scaling.sh: $csv is not a bench_scaling CSV" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
# The shapes in CSV order (a CSV without a model column is one shape).
if [ -n "$model" ]; then
  models=$(awk -F, -v m="$model" 'NR > 1 && !seen[$m]++ { print $m }' "$csv")
else
  models=model
fi
# One file per shape and thread count (gnuplot breaks a line at every filtered-out point).
n=0
for m in $models; do
  n=$((n + 1))
  for t in 1 2; do
    awk -F, -v c="$thr" -v t="$t" -v mc="${model:-0}" -v m="$m" \
      'NR > 1 && $c == t && (mc == 0 || $mc == m)' "$csv" > "$tmp/$m.t$t.csv"
  done
done
{
  echo 'set datafile separator ","'
  echo "set terminal pngcairo size $((560 * n)),620 noenhanced font \",11\""
  echo "set output \"$out\""
  echo "set multiplot layout 1,$n title \"sfcarve carve: time vs cells (bench_scaling), medians\""
  echo 'set logscale xy'
  echo 'set grid'
  echo 'set key top left font ",9"'
  echo 'set xlabel "carvable cells"'
  echo 'set ylabel "wall time, s"'
  for m in $models; do
    a="$tmp/$m.t1.csv"; b="$tmp/$m.t2.csv"
    echo "set title \"$m\""
    echo "plot \"$a\" using $cells:$total with linespoints dt 2 lw 2 pt 6 lc 1 title \"total, 1 thread\", \\"
    echo "     \"$b\" using $cells:$total with linespoints lw 2 pt 7 lc 1 title \"total, 2 threads\", \\"
    echo "     \"$a\" using $cells:$shell with linespoints dt 2 pt 6 lc 2 title \"shell, 1\", \\"
    echo "     \"$b\" using $cells:$shell with linespoints pt 7 lc 2 title \"shell, 2\", \\"
    echo "     \"$a\" using $cells:$voids with linespoints dt 2 pt 6 lc 3 title \"voids, 1\", \\"
    echo "     \"$b\" using $cells:$voids with linespoints pt 7 lc 3 title \"voids, 2\", \\"
    echo "     \"$a\" using $cells:$refine with linespoints dt 2 pt 6 lc 4 title \"refine, 1\", \\"
    echo "     \"$b\" using $cells:$refine with linespoints pt 7 lc 4 title \"refine, 2\", \\"
    echo "     \"$a\" using $cells:$solve with linespoints dt 2 pt 6 lc 7 title \"solve, 1\", \\"
    echo "     \"$b\" using $cells:$solve with linespoints pt 7 lc 7 title \"solve, 2\""
  done
  echo 'unset multiplot'
} > "$tmp/plot.gp"
gnuplot "$tmp/plot.gp"
echo "wrote $out"
