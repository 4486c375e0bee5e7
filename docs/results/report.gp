# The report's figures (written by mrta report). Run from this folder: gnuplot report.gp
TERM = (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) ? "pngcairo noenhanced font 'sans,10'" : "png truecolor noenhanced"
init = 'reset; set datafile missing "NaN"; set grid; set autoscale yfix; set offsets 0, 0, graph 0.05, graph 0.05'

# Fig. 4: learning curves
@init
eval 'set terminal '.TERM.' size 1500,450'
set output "fig4_learning.png"
set multiplot layout 1,3 title "Learning curves (validation: greedy, fixed set)"
set xlabel "epoch"
set key below
set ylabel "validation cost"
plot "learning_cam.dat" using 1:2 with linespoints lc rgb "#1f77b4" lw 2 dt 1 pt 7 ps 0.5 title "CAM", "learning_am.dat" using 1:2 with linespoints lc rgb "#d62728" lw 2 dt 1 pt 7 ps 0.5 title "AM", "learning_cam-pooled.dat" using 1:2 with linespoints lc rgb "#17becf" lw 2 dt 1 pt 7 ps 0.5 title "CAM-pooled", "learning_am-pooled.dat" using 1:2 with linespoints lc rgb "#e377c2" lw 2 dt 1 pt 7 ps 0.5 title "AM-pooled", "learning_cam-live.dat" using 1:2 with linespoints lc rgb "#8c564b" lw 2 dt 1 pt 7 ps 0.5 title "CAM-live"
set ylabel "validation completion %"
plot "learning_cam.dat" using 1:3 with linespoints lc rgb "#1f77b4" lw 2 dt 1 pt 7 ps 0.5 title "CAM", "learning_am.dat" using 1:3 with linespoints lc rgb "#d62728" lw 2 dt 1 pt 7 ps 0.5 title "AM", "learning_cam-pooled.dat" using 1:3 with linespoints lc rgb "#17becf" lw 2 dt 1 pt 7 ps 0.5 title "CAM-pooled", "learning_am-pooled.dat" using 1:3 with linespoints lc rgb "#e377c2" lw 2 dt 1 pt 7 ps 0.5 title "AM-pooled", "learning_cam-live.dat" using 1:3 with linespoints lc rgb "#8c564b" lw 2 dt 1 pt 7 ps 0.5 title "CAM-live"
set ylabel "training cost (mean over the epoch's steps)"
plot "learning_cam.dat" using 1:4 with linespoints lc rgb "#1f77b4" lw 2 dt 1 pt 7 ps 0.5 title "CAM", "learning_am.dat" using 1:4 with linespoints lc rgb "#d62728" lw 2 dt 1 pt 7 ps 0.5 title "AM", "learning_cam-pooled.dat" using 1:4 with linespoints lc rgb "#17becf" lw 2 dt 1 pt 7 ps 0.5 title "CAM-pooled", "learning_am-pooled.dat" using 1:4 with linespoints lc rgb "#e377c2" lw 2 dt 1 pt 7 ps 0.5 title "AM-pooled", "learning_cam-live.dat" using 1:4 with linespoints lc rgb "#8c564b" lw 2 dt 1 pt 7 ps 0.5 title "CAM-live"
unset multiplot

# Fig. 5: box plots, 200 tasks, 20 UAVs
@init
eval 'set terminal '.TERM.' size 1500,520'
set output "fig5_boxplots.png"
set multiplot layout 1,2 title "200 tasks, 20 UAVs, 100 scenarios of the authors' test set (paper rules)"
set style fill solid 0.35 border -1
set style boxplot outliers pointtype 7
set pointsize 0.4
set boxwidth 0.6
unset key
set xtics rotate by -30 ("random" 1, "feas-rnd" 2, "edf" 3, "nearest" 4, "slack" 5, "CAM" 6, "AM" 7, "CAM-pooled" 8, "AM-pooled" 9, "CAM-live" 10)
set xrange [0.3:10.7]
set ylabel "cost (lower is better)"
plot "box_cost.dat" using (1):1 with boxplot lc rgb "#7f7f7f", \
     "box_cost.dat" using (2):2 with boxplot lc rgb "#bcbd22", \
     "box_cost.dat" using (3):3 with boxplot lc rgb "#ff7f0e", \
     "box_cost.dat" using (4):4 with boxplot lc rgb "#2ca02c", \
     "box_cost.dat" using (5):5 with boxplot lc rgb "#9467bd", \
     "box_cost.dat" using (6):6 with boxplot lc rgb "#1f77b4", \
     "box_cost.dat" using (7):7 with boxplot lc rgb "#d62728", \
     "box_cost.dat" using (8):8 with boxplot lc rgb "#17becf", \
     "box_cost.dat" using (9):9 with boxplot lc rgb "#e377c2", \
     "box_cost.dat" using (10):10 with boxplot lc rgb "#8c564b"
set ylabel "tasks completed %"
plot "box_completion.dat" using (1):1 with boxplot lc rgb "#7f7f7f", \
     "box_completion.dat" using (2):2 with boxplot lc rgb "#bcbd22", \
     "box_completion.dat" using (3):3 with boxplot lc rgb "#ff7f0e", \
     "box_completion.dat" using (4):4 with boxplot lc rgb "#2ca02c", \
     "box_completion.dat" using (5):5 with boxplot lc rgb "#9467bd", \
     "box_completion.dat" using (6):6 with boxplot lc rgb "#1f77b4", \
     "box_completion.dat" using (7):7 with boxplot lc rgb "#d62728", \
     "box_completion.dat" using (8):8 with boxplot lc rgb "#17becf", \
     "box_completion.dat" using (9):9 with boxplot lc rgb "#e377c2", \
     "box_completion.dat" using (10):10 with boxplot lc rgb "#8c564b"
unset multiplot

# Fig. 6: against the task count, 20 UAVs, 95 % confidence bands
@init
eval 'set terminal '.TERM.' size 1500,520'
set output "fig6_scaling.png"
set multiplot layout 1,2 title "20 UAVs, 100 scenarios per task count; bands: mean +- 1.96 sd / sqrt(n)"
set xlabel "tasks"
set xtics (50, 100, 150, 200)
set xrange [40:210]
set style fill transparent solid 0.15 noborder
set key outside right
set ylabel "mean cost"
plot "scaling.dat" index 0 using 1:3:4 with filledcurves lc rgb "#7f7f7f" lw 1 dt 2 notitle, "" index 0 using 1:2 with linespoints lc rgb "#7f7f7f" lw 1 dt 2 pt 7 title "random", \
     "scaling.dat" index 1 using 1:3:4 with filledcurves lc rgb "#bcbd22" lw 1 dt 2 notitle, "" index 1 using 1:2 with linespoints lc rgb "#bcbd22" lw 1 dt 2 pt 7 title "feas-rnd", \
     "scaling.dat" index 2 using 1:3:4 with filledcurves lc rgb "#ff7f0e" lw 1 dt 2 notitle, "" index 2 using 1:2 with linespoints lc rgb "#ff7f0e" lw 1 dt 2 pt 7 title "edf", \
     "scaling.dat" index 3 using 1:3:4 with filledcurves lc rgb "#2ca02c" lw 1 dt 2 notitle, "" index 3 using 1:2 with linespoints lc rgb "#2ca02c" lw 1 dt 2 pt 7 title "nearest", \
     "scaling.dat" index 4 using 1:3:4 with filledcurves lc rgb "#9467bd" lw 1 dt 2 notitle, "" index 4 using 1:2 with linespoints lc rgb "#9467bd" lw 1 dt 2 pt 7 title "slack", \
     "scaling.dat" index 5 using 1:3:4 with filledcurves lc rgb "#1f77b4" lw 2 dt 1 notitle, "" index 5 using 1:2 with linespoints lc rgb "#1f77b4" lw 2 dt 1 pt 7 title "CAM", \
     "scaling.dat" index 6 using 1:3:4 with filledcurves lc rgb "#d62728" lw 2 dt 1 notitle, "" index 6 using 1:2 with linespoints lc rgb "#d62728" lw 2 dt 1 pt 7 title "AM", \
     "scaling.dat" index 7 using 1:3:4 with filledcurves lc rgb "#17becf" lw 2 dt 1 notitle, "" index 7 using 1:2 with linespoints lc rgb "#17becf" lw 2 dt 1 pt 7 title "CAM-pooled", \
     "scaling.dat" index 8 using 1:3:4 with filledcurves lc rgb "#e377c2" lw 2 dt 1 notitle, "" index 8 using 1:2 with linespoints lc rgb "#e377c2" lw 2 dt 1 pt 7 title "AM-pooled", \
     "scaling.dat" index 9 using 1:3:4 with filledcurves lc rgb "#8c564b" lw 2 dt 1 notitle, "" index 9 using 1:2 with linespoints lc rgb "#8c564b" lw 2 dt 1 pt 7 title "CAM-live"
set ylabel "mean tasks completed %"
plot "scaling.dat" index 0 using 1:6:7 with filledcurves lc rgb "#7f7f7f" lw 1 dt 2 notitle, "" index 0 using 1:5 with linespoints lc rgb "#7f7f7f" lw 1 dt 2 pt 7 title "random", \
     "scaling.dat" index 1 using 1:6:7 with filledcurves lc rgb "#bcbd22" lw 1 dt 2 notitle, "" index 1 using 1:5 with linespoints lc rgb "#bcbd22" lw 1 dt 2 pt 7 title "feas-rnd", \
     "scaling.dat" index 2 using 1:6:7 with filledcurves lc rgb "#ff7f0e" lw 1 dt 2 notitle, "" index 2 using 1:5 with linespoints lc rgb "#ff7f0e" lw 1 dt 2 pt 7 title "edf", \
     "scaling.dat" index 3 using 1:6:7 with filledcurves lc rgb "#2ca02c" lw 1 dt 2 notitle, "" index 3 using 1:5 with linespoints lc rgb "#2ca02c" lw 1 dt 2 pt 7 title "nearest", \
     "scaling.dat" index 4 using 1:6:7 with filledcurves lc rgb "#9467bd" lw 1 dt 2 notitle, "" index 4 using 1:5 with linespoints lc rgb "#9467bd" lw 1 dt 2 pt 7 title "slack", \
     "scaling.dat" index 5 using 1:6:7 with filledcurves lc rgb "#1f77b4" lw 2 dt 1 notitle, "" index 5 using 1:5 with linespoints lc rgb "#1f77b4" lw 2 dt 1 pt 7 title "CAM", \
     "scaling.dat" index 6 using 1:6:7 with filledcurves lc rgb "#d62728" lw 2 dt 1 notitle, "" index 6 using 1:5 with linespoints lc rgb "#d62728" lw 2 dt 1 pt 7 title "AM", \
     "scaling.dat" index 7 using 1:6:7 with filledcurves lc rgb "#17becf" lw 2 dt 1 notitle, "" index 7 using 1:5 with linespoints lc rgb "#17becf" lw 2 dt 1 pt 7 title "CAM-pooled", \
     "scaling.dat" index 8 using 1:6:7 with filledcurves lc rgb "#e377c2" lw 2 dt 1 notitle, "" index 8 using 1:5 with linespoints lc rgb "#e377c2" lw 2 dt 1 pt 7 title "AM-pooled", \
     "scaling.dat" index 9 using 1:6:7 with filledcurves lc rgb "#8c564b" lw 2 dt 1 notitle, "" index 9 using 1:5 with linespoints lc rgb "#8c564b" lw 2 dt 1 pt 7 title "CAM-live"
unset multiplot

# Fig. 7: completion against the CPU time per mission, 200 tasks, 5 UAVs
@init
eval 'set terminal '.TERM.' size 900,520'
set output "fig7_budget.png"
set logscale x
set title "200 tasks, 5 UAVs, 20 scenarios of the authors' test set (paper rules)"
set xlabel "CPU seconds per mission (one thread)"
set ylabel "mean tasks completed %"
set key bottom right
plot "budget.dat" index 2 using 1:2 with linespoints lw 2 pt 7 lc rgb "#d62728" title "search", "" index 1 using 1:2 with linespoints lw 2 pt 5 lc rgb "#17becf" title "best-of-K, t=0.5", "" index 0 using 1:2 with points pt 9 ps 2 lc rgb "#1f77b4" title "greedy"
