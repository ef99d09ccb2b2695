set terminal pngcairo size 1000,700
$d0 << EOD
0 2.09406401
1 2.051948622
2 1.69312929
3 1.618176236
4 2.056792058
5 1.156355356
6 4.371701341
7 2.039020296
8 2.038796206
9 2.112157966
10 2.119967825
EOD
$d1 << EOD
0 1.921042213
1 1.922772992
2 1.575891432
3 1.535521553
4 1.93424857
5 1.117255354
6 1.859303943
7 2.003992659
8 1.886743759
9 1.933828951
10 2.000739186
EOD
$d2 << EOD
0 1
1 1
2 1
3 1
4 1
5 1
6 1
7 1
8 1
9 1
10 1
EOD
$d3 << EOD
0 2.09406401 0.1384866555
1 2.051948622 0.1131718992
2 1.69312929 0.07986614604
3 1.618176236 0.08198457305
4 2.056792058 0.143238567
5 1.156355356 0.01897275043
6 4.371701341 0.1196566752
7 2.039020296 0.1194849008
8 2.038796206 0.08701650212
9 2.112157966 0.1309093524
10 2.119967825 0.1109862686
EOD
set encoding utf8
set termoption noenhanced
set grid
set key outside right top
set xlabel 'label'
set ylabel 'eta_r = solvent + hydrodynamic + contact'
set boxwidth 0.6
set style fill solid 0.8 border -1
set yrange [0:*]
set xrange [-0.6:10.6]
set xtics rotate by -35 ('base' 0, 'tall_box' 1, 'isotropic' 2, 'isotropic_gamma1000' 3, 'gamma1000' 4, 'explicit' 5, 'mu5' 6, 'frictionless' 7, 'no_rotation' 8, 're1' 9, 'gamma1000_k1' 10)
plot $d0 using 1:2 with boxes lc rgb '#d62728' title 'contact (eta_contact)', \
     $d1 using 1:2 with boxes lc rgb '#1f77b4' title 'hydrodynamic (eta_hydro - 1)', \
     $d2 using 1:2 with boxes lc rgb '#bbbbbb' title 'solvent (1)', \
     $d3 using 1:2:3 with yerrorbars pt 7 lc rgb 'black' title 'eta_r +- stderr'
