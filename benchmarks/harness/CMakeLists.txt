# The benchmark harness (`mcverify bench`, issue 12): ablation trials, result files, tables, MPI ranks. Always
# built (the CLI links it); the performance benchmarks beside it are built only with MCVERIFY_BUILD_BENCHMARKS.
find_package(MPI REQUIRED COMPONENTS C)
add_library(mcv_bench trial.cpp designers.cpp run_trial.cpp results_store.cpp tables.cpp mpi_ranks.cpp ablation.cpp
            generalise.cpp verifier.cpp pool.cpp)
mcverify_module(mcv_bench)
target_link_libraries(mcv_bench PUBLIC mcv_synth mcv_exec mcv_core PRIVATE MPI::MPI_C Threads::Threads yaml-cpp)
# The C API only (Open MPI's mpi.h would otherwise pull in its deprecated C++ bindings, not linked here).
target_compile_definitions(mcv_bench PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
