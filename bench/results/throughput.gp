# gnuplot throughput.gp (run in the results directory): scaling with light count
set terminal pngcairo size 1100,700 font 'Sans,10'
set output 'throughput_scaling.png'
set logscale x 2
set logscale y
set grid
set key left top
set xlabel 'point lights N (1920x1080, LCG workload, s = 32)'
set ylabel 'kernel ms per frame (median)'
set y2label 'Mpl/s'
set y2tics
set ytics nomirror
set title 'clshade and the hand-vectorised loop: time and throughput against light count' noenhanced
plot 'throughput_lights.dat' using 1:2 with linespoints pt 7 title 'precise ms', '' using 1:4 with linespoints pt 9 title 'hand-vectorised C++ ms', '' using 1:3 axes x1y2 with lines dt 2 title 'precise Mpl/s', '' using 1:5 axes x1y2 with lines dt 4 title 'hand-vectorised Mpl/s'
