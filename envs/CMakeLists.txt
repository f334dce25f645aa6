# sprout_envs: the env interface, the registry, the test envs and the ODE envs.
add_library(sprout_envs
  src/registry.cpp src/point_mass.cpp src/dummy_env.cpp
  src/ode/ode_runtime.cpp src/ode/ode_scene.cpp
  src/half_cheetah.cpp src/humanoid.cpp src/humanoid_model.cpp)
target_include_directories(sprout_envs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sprout_envs PUBLIC sprout_util sprout_protocol PRIVATE PkgConfig::ODE)
