# derivlab/config/textproto.h against a real schema (plant.proto); no DDS.
derivlab_gtest(derivlab_config_test SOURCES textproto_test.cpp
               LIBS derivlab::config derivlab::config_proto LABELS config)
