cmake_policy(SET CMP0057 NEW)  # if(... IN_LIST ...)
# Fails when a source file of a layer includes a project header of a layer it may not use.
#   cmake -DLAYER=<folder> -DALLOWED=<folder;folder;...> -DSOURCES=<file;file;...> -DSTAMP=<file>
#     -P scripts/check_layers.cmake
# Folders are include prefixes ("render/geometry", "train/model"); a header's folder is the
# directory part of its include path, so "render/io" does not admit "render/io/codec".
foreach(source IN LISTS SOURCES)
  file(STRINGS "${source}" lines REGEX "^#include \"(render|train)/")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" header "${line}")
    get_filename_component(folder "${header}" DIRECTORY)
    if(NOT folder STREQUAL LAYER AND NOT folder IN_LIST ALLOWED)
      message(FATAL_ERROR "layering: ${source} (layer ${LAYER}) includes \"${header}\", but "
                          "${folder} is not among the layers it depends on: ${ALLOWED}. "
                          "Move the type to the layer that owns it, or state the dependency in "
                          "the layer's rdpn_layer(... DEPENDS ...).")
    endif()
  endforeach()
endforeach()
file(WRITE "${STAMP}" "ok\n")
