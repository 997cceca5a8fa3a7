# derivlab-plant's plain library: models, sensor, pacing (no DDS).
derivlab_gtest(derivlab_plant_test SOURCES plant_test.cpp LIBS derivlab_plant_models
               LABELS plant TIMEOUT 60)
