# Tools built into the `geoposed` executable: each folder is one library.
foreach(tool simulate bench export)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    add_subdirectory(${tool})
  endif()
endforeach()
