# The robot bridge: the authenticated UDP protocol (docs/robot-protocol.md), the loopback robot server and the
# network robot the executor drives (exec/robot_interface.h).
if(NOT TARGET mcv_exec)
  message(STATUS "bridge: mcv_exec missing, mcv_bridge not built")
  return()
endif()
add_library(mcv_bridge network_robot.cpp protocol.cpp robot_server.cpp udp.cpp)
mcverify_module(mcv_bridge)
target_link_libraries(mcv_bridge PUBLIC mcv_exec mcv_models mcv_core PRIVATE OpenSSL::Crypto)
