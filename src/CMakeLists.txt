# Modules in data-flow order; each src/<module>/CMakeLists.txt calls safelane_add_module().
foreach(module core dynamics prediction safety planning control traffic sim experiment analysis)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# safelane::all links every module: what an application normally wants.
add_library(safelane_all INTERFACE)
add_library(safelane::all ALIAS safelane_all)
set_target_properties(safelane_all PROPERTIES EXPORT_NAME all)
target_link_libraries(safelane_all INTERFACE ${SAFELANE_MODULES})

add_subdirectory(cli)
