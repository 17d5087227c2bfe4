# One folder per tool library.
foreach(t simulate bench export)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}/CMakeLists.txt)
    add_subdirectory(${t})
  endif()
endforeach()
