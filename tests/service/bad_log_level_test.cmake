# cmake -DSERVICE=<service binary> -DSOURCE=flag|variable -P bad_log_level_test.cmake
# Runs the service with the misspelt log level "loud" in --log-level or in $DERIVLAB_LOG_LEVEL
# and expects exit code 2 (EndReason::kBadConfig) and an error naming the source and the value.
if(SOURCE STREQUAL "flag")
  set(args --log-level loud)
  set(named "--log-level \"loud\"")
else()
  set(ENV{DERIVLAB_LOG_LEVEL} loud)
  set(named "DERIVLAB_LOG_LEVEL \"loud\"")
endif()
# The config file need not exist: the level is checked before the config is read.
execute_process(COMMAND ${SERVICE} --config does-not-exist.textproto ${args}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 20)
string(FIND "${err}" "${named} is not a log level (trace, debug, info, warn or error)" at)
if(NOT rc EQUAL 2 OR at EQUAL -1)
  message(FATAL_ERROR "${SERVICE} with log level \"loud\" from the ${SOURCE}: expected exit code "
                      "2 and an error naming ${named}, got ${rc}:\n${err}\n${out}")
endif()
