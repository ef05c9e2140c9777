# gnuplot shadows.gp (run in the results directory): fast shadows' error against build time
set terminal pngcairo size 1200,800 enhanced font 'Sans,10'
set output 'shadows.png'
set logscale xy
set grid
set format y '10^{%L}'
set yrange [5e-10:2]
set xrange [3.99032:195.901]
set xlabel 'ms to build the visibility of 8 point lights at 1920x1080 (median; s = fast grid stride)'
set ylabel 'error against exact visibility (0 drawn at 1e-9)'
set title 'clshade shadows: error against build time (the unshadowed kernel: 8.42 ms, dashed)'
set key top right
set arrow from 8.41598, graph 0 to 8.41598, graph 1 nohead dt 2 lc rgb 'gray40'
plot 'shadows_points.dat' using 1:2 with linespoints pt 7 ps 1.3 lc 1 title 'share of pixels whose visibility differs', \
     '' using 1:3 with linespoints pt 5 ps 1.2 lc 2 title 'max abs image error', \
     '' using 1:4 with linespoints pt 9 ps 1.3 lc 3 title 'mean abs image error', \
     '' using 1:2:5 with labels offset char 0.8,0.8 left font ',9' notitle
