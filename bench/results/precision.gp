# gnuplot precision.gp (run in the results directory): error against run time
set terminal pngcairo size 1400,900 enhanced font 'Sans,10'
set output 'precision.png'
set logscale xy
set grid
set format y '10^{%L}'
set xlabel 'ms per frame (kernel median, 1920x1080, pthread-skylake-avx512-AMD EPYC)' noenhanced
set ylabel 'max relative error vs double reference (|a-b|/max(|b|, 1e-3); 0 shown as 1e-9)'
set title 'clshade precision modes: error against run time (lines: Pareto front per scene)'
set key outside right top
plot 'precision_front.dat' index 0 using 1:2 with lines lc 1 lw 2 notitle, 'precision_points.dat' index 0 using 1:2 with points pt 7 ps 1.3 lc 1 title 'lcg1' noenhanced, 'precision_points.dat' index 0 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 1 noenhanced notitle, \
     'precision_front.dat' index 1 using 1:2 with lines lc 2 lw 2 notitle, 'precision_points.dat' index 1 using 1:2 with points pt 7 ps 1.3 lc 2 title 'lcg8' noenhanced, 'precision_points.dat' index 1 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 2 noenhanced notitle, \
     'precision_front.dat' index 2 using 1:2 with lines lc 3 lw 2 notitle, 'precision_points.dat' index 2 using 1:2 with points pt 7 ps 1.3 lc 3 title 'lcg64' noenhanced, 'precision_points.dat' index 2 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 3 noenhanced notitle, \
     'precision_front.dat' index 3 using 1:2 with lines lc 4 lw 2 notitle, 'precision_points.dat' index 3 using 1:2 with points pt 7 ps 1.3 lc 4 title 'lcg256' noenhanced, 'precision_points.dat' index 3 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 4 noenhanced notitle, \
     'precision_front.dat' index 4 using 1:2 with lines lc 5 lw 2 notitle, 'precision_points.dat' index 4 using 1:2 with points pt 7 ps 1.3 lc 5 title 'mixed' noenhanced, 'precision_points.dat' index 4 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 5 noenhanced notitle, \
     'precision_front.dat' index 5 using 1:2 with lines lc 6 lw 2 notitle, 'precision_points.dat' index 5 using 1:2 with points pt 7 ps 1.3 lc 6 title 'stiff_s1e4_1e6' noenhanced, 'precision_points.dat' index 5 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 6 noenhanced notitle, \
     'precision_front.dat' index 6 using 1:2 with lines lc 7 lw 2 notitle, 'precision_points.dat' index 6 using 1:2 with points pt 7 ps 1.3 lc 7 title 'stiff_s1e6_1e6' noenhanced, 'precision_points.dat' index 6 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 7 noenhanced notitle, \
     'precision_front.dat' index 7 using 1:2 with lines lc 8 lw 2 notitle, 'precision_points.dat' index 7 using 1:2 with points pt 7 ps 1.3 lc 8 title 'stiff_s1e6_0' noenhanced, 'precision_points.dat' index 7 using 1:2:3 with labels offset char 0.6,0.6 left font ',8' tc lt 8 noenhanced notitle
