# Every cli/cmd_*.cpp is a subcommand that registers itself; they are compiled into the executable directly
# (not a static library) so their registrars always run.
file(GLOB MCV_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
mcverify_executable(mcverify main.cpp command.cpp ${MCV_CLI_COMMANDS})
mcverify_module(mcverify)
target_link_libraries(mcverify PRIVATE mcv_core CLI11::CLI11 fmt::fmt)
# Modules the subcommands use are linked when they exist.
foreach(lib mcv_lang mcv_verify mcv_models mcv_controllers mcv_exec mcv_bridge mcv_synth mcv_reports mcv_bench)
  if(TARGET ${lib})
    target_link_libraries(mcverify PRIVATE ${lib})
  endif()
endforeach()
set_target_properties(mcverify PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Open MPI first: Ipopt's sequential MUMPS (libdmumps_seq) exports dummy MPI_Init, MPI_Comm_rank, MPI_Finalize and
# MPI_Wtime, and the dynamic linker binds to whichever library comes first in the executable's NEEDED list; behind
# MUMPS, `mpirun -np 2 mcverify bench ...` ranks saw rank 0 and never finalized MPI (BenchCli.Mpirun...).
if(TARGET mcv_bench)
  find_package(MPI REQUIRED COMPONENTS C)
  # One option string: CMake de-duplicates repeated link options such as "--push-state".
  target_link_options(mcverify PRIVATE "LINKER:--push-state,--no-as-needed,${MPI_mpi_LIBRARY},--pop-state")
endif()
