# mc-record throughput from K fake GigE Vision cameras (1 MP) at rising frame
# rates: a script around mc-fake-cameras and mc-record (needs root for the
# loopback addresses). Run build/bin/record_bench --help.
if(TARGET mc-record AND TARGET mc-fake-cameras AND TARGET mc-synth)
  configure_file(record_bench.sh ${PROJECT_BINARY_DIR}/bin/record_bench COPYONLY)
endif()
