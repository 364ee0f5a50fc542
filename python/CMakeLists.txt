# The Python module `metarl` (build/python/metarl.cpython-*.so): PYTHONPATH=build/python.
pybind11_add_module(metarl_python MODULE NO_EXTRAS module.cpp task_bindings.cpp bayes_bindings.cpp
                    policy_bindings.cpp)
set_target_properties(metarl_python PROPERTIES OUTPUT_NAME metarl LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(metarl_python PRIVATE metarl_agents)
add_dependencies(metarl_python metarl_version)
target_include_directories(metarl_python PRIVATE ${METARL_GENERATED_DIR})
# Gymnasium's API in Python (gym_api.py), compiled into the module as a string.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gym_api.py)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/gym_api.py METARL_GYM_API_SOURCE)
configure_file(gym_api_source.h.in ${METARL_GENERATED_DIR}/gym_api_source.h @ONLY)
