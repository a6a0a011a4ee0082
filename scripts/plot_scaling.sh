#!/bin/sh
# Plots the CSV of bench_scaling (--csv FILE) as log-log wall time vs cells, one line per thread
# count, into docs/images/scaling.png (or OUT).
#   scripts/plot_scaling.sh scaling.csv [OUT.png]
# Needs gnuplot (Debian: apt-get install -y gnuplot-nox).
set -eu
csv=${1:?usage: plot_scaling.sh SCALING.csv [OUT.png]}
out=${2:-docs/images/scaling.png}
command -v gnuplot >/dev/null || { echo "plot_scaling.sh: gnuplot not found (apt-get install -y gnuplot-nox)" >&2; exit 2; }
mkdir -p "$(dirname "$out")"
# Column numbers from the header, so the CSV may gain columns.
col() { head -1 "$csv" | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
cells=$(col cells); thr=$(col threads); total=$(col total_s)
refine=$(col refine_s); solve=$(col solve_s); voids=$(col voids_s); shell=$(col shell_s)
[ -n "$cells" ] && [ -n "$thr" ] && [ -n "$total" ] || { echo "plot_scaling.sh: $csv is not a bench_scaling CSV" >&2; exit 2; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
# One file per thread count (gnuplot breaks a line at every filtered-out point).
for t in 1 2; do awk -F, -v c="$thr" -v t="$t" 'NR > 1 && $c == t' "$csv" > "$tmp/t$t.csv"; done
gnuplot <<GP
set datafile separator ","
set terminal pngcairo size 900,620 noenhanced font ",11"
set output "$out"
set logscale xy
set grid
set key top left
set xlabel "carvable cells"
set ylabel "wall time, s (median)"
set title "sfcarve carve: time vs cells (bench_scaling)"
plot "$tmp/t1.csv" using $cells:$total with linespoints lw 2 pt 7 title "total, 1 thread", \\
     "$tmp/t2.csv" using $cells:$total with linespoints lw 2 pt 5 title "total, 2 threads", \\
     "$tmp/t1.csv" using $cells:$voids with linespoints dt 4 pt 6 title "voids, 1 thread", \\
     "$tmp/t2.csv" using $cells:$voids with linespoints dt 4 pt 4 title "voids, 2 threads", \\
     "$tmp/t1.csv" using $cells:$refine with linespoints dt 2 pt 6 title "refine, 1 thread", \\
     "$tmp/t2.csv" using $cells:$refine with linespoints dt 2 pt 4 title "refine, 2 threads", \\
     "$tmp/t1.csv" using $cells:$solve with linespoints dt 3 pt 6 title "solve, 1 thread", \\
     "$tmp/t2.csv" using $cells:$solve with linespoints dt 3 pt 4 title "solve, 2 threads", \\
     "$tmp/t1.csv" using $cells:$shell with linespoints dt 5 pt 6 title "shell, 1 thread", \\
     "$tmp/t2.csv" using $cells:$shell with linespoints dt 5 pt 4 title "shell, 2 threads"
GP
echo "wrote $out"
