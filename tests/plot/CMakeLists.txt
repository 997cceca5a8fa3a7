# derivlab/plot/plot.h: CSV files and gnuplot PNGs (the PNG test skips without gnuplot).
derivlab_gtest(derivlab_plot_test SOURCES plot_test.cpp LIBS derivlab::plot LABELS plot)
