# The lab across several hosts on one machine: network namespaces joined by a bridge, one
# service (or two) per namespace, the real lab's Cyclone DDS profile (lab-network.xml, multicast
# discovery on the namespace's veth), compared with the same lab on loopback; then packet loss
# (iptables statistic) and, for Chen, a 2 s partition. Needs root and `ip netns` (fails, with the
# reason, without them). The loopback reference runs use DDS domains 160 (chen) and 161
# (pendulum); inside the namespaces nothing else can hear them. Measured on the 2-core
# development machine (load 2-15): chen 50-70 s; pendulum (loopback, hosts, 5 % and 20 % loss, a
# 2 s partition: five experiments) 5-6 min (it is also labelled long).
foreach(case chen pendulum)
  add_test(NAME netns.${case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_lab_test.sh ${case})
endforeach()
set_tests_properties(netns.chen PROPERTIES ENVIRONMENT
  "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};DERIVLAB_NETNS_DOMAIN=160")
set_tests_properties(netns.pendulum PROPERTIES ENVIRONMENT
  "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};DERIVLAB_NETNS_DOMAIN=161")
# One at a time: each runs a real-time lab whose figures suffer from a second one beside it.
set_tests_properties(netns.chen netns.pendulum PROPERTIES
  TIMEOUT 900 LABELS "netns;multiprocess" RESOURCE_LOCK derivlab_netns)
set_tests_properties(netns.pendulum PROPERTIES LABELS "netns;multiprocess;long")
# The Chen A/B lab with DDS Security, every service on a host of its own with its role's
# identity, beside a stranger host without credentials (a recorder and a set-variant) and an
# operator host. DDS domain 162 (inside the namespaces only).
if(TARGET derivlab-recorder)
  add_test(NAME netns.chen-secure COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_lab_test.sh chen-secure)
  set_tests_properties(netns.chen-secure PROPERTIES
    ENVIRONMENT "CYCLONEDDS_URI=${DERIVLAB_DDS_URI};DERIVLAB_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};DERIVLAB_NETNS_DOMAIN=162"
    TIMEOUT 600 LABELS "netns;security;multiprocess" RESOURCE_LOCK derivlab_netns)
endif()
