# mcv_models: URDF robots, scenes and the Simbody plant behind a plain C++ facade (plant.h).
find_package(Simbody REQUIRED)
# Debian's liburdfdom-dev ships a CMake config (urdfdom::urdfdom_model) with console_bridge as a dependency.
find_package(urdfdom REQUIRED)

add_library(mcv_models spatial.cpp urdf_loader.cpp ik.cpp scene.cpp scene_cart_pole.cpp scene_door.cpp scene_pick_place.cpp scene_wipe.cpp plant.cpp)
mcverify_module(mcv_models)
mcverify_uses_simbody(mcv_models)
target_link_libraries(mcv_models PUBLIC mcv_core Eigen3::Eigen PRIVATE urdfdom::urdfdom_model)
# urdf_path() finds models/robots/ in the source tree unless MCVERIFY_DATA_DIR is set.
target_compile_definitions(mcv_models PRIVATE MCVERIFY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
