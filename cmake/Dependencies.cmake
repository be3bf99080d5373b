# Every dependency comes from a Debian 12 package (deploy/install-deps.sh).
# Names and pitfalls: shared/STACK.md.

find_package(TBB CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(pugixml CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)  # the sample sets' manifest.json
find_package(CLI11 CONFIG REQUIRED)
find_package(libjpeg-turbo CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)  # gzip-encoded NRRD and .nii.gz (farm_io)
find_package(embree 3 CONFIG REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(Freetype REQUIRED)  # overlay text (farm_overlay)
find_package(hwy CONFIG REQUIRED)  # SIMD packets with run-time dispatch (farm/render/raycaster_simd.cpp)
# The overlays' font: DejaVu Sans of fonts-dejavu-core, compiled into farm_overlay.
find_file(VOLFARM_FONT_FILE DejaVuSans.ttf PATHS /usr/share/fonts/truetype/dejavu NO_DEFAULT_PATH REQUIRED)

# OpenVDB ships only a Find module, and its Boost lookup needs iostreams.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)

find_package(PkgConfig REQUIRED)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale)

if(VOLFARM_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  include(GoogleTest)
endif()

# The front door (proto/, scheduler/, client/): ZeroMQ with CURVE (libsodium
# underneath, also our SHA-256), protobuf messages, the SQLite queue.
find_package(cppzmq CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(SQLite3 REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

# farm-client view: the explorer page's loopback server. Debian builds
# cpp-httplib as a library; its pkg-config flags (OpenSSL support) must match.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
