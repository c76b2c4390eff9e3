set terminal pngcairo size 960,640 font ',10' noenhanced
set output 'sweep_cup.png'
set logscale xy
set grid
set xrange [0.005:17.5277]
set title "cup: CPU time in ash_step against error\n(RMS distance / side, worst step; the reference, error 0, drawn at 0.01 %)"
set xlabel 'error (% of the sheet side)'
set ylabel 'thread CPU s in ash_step (median)'
set key outside right top
set arrow 1 from 1, graph 0 to 1, graph 1 nohead dt 3 lc rgb '#777777'
set arrow 2 from 2, graph 0 to 2, graph 1 nohead dt 3 lc rgb '#777777'
plot 'sweep_cup_paper_uniform.dat' u 1:2 w p pt 5 ps 1.3 lc rgb '#1f4e9c' t 'uniform, paper rule', \
     'sweep_cup_paper_adaptive.dat' u 1:2 w p pt 7 ps 1.3 lc rgb '#d0452a' t 'adaptive, paper rule', \
     'sweep_cup_paper_pareto.dat' u 1:2 w steps lw 2 lc rgb '#d0452a' t 'Pareto front, paper rule'
