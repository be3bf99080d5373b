# The Debian package: `cpack -G DEB` in the build folder (or
# `cmake --build build/release --target package`) writes
# volfarm_VERSION_amd64.deb with what cmake/Install.cmake installs, under /usr.
# Library dependencies come from dpkg-shlibdeps; the programs the tools start
# (mpirun) and the overlays' font are listed. The service is installed, not
# enabled (no postinst); prerm stops and disables it if an administrator
# enabled it, so that a removal leaves no unit link behind.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME volfarm)
set(CPACK_PACKAGE_VENDOR volfarm)
set(CPACK_PACKAGE_CONTACT "volfarm maintainers <volfarm@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "distributed MPI volume render farm: sample images and keyframed videos")
# The package's long description (CPack puts the summary above it and indents it).
set(CPACK_PACKAGE_DESCRIPTION "volfarm ray-casts large, time-varying volumes (OpenVDB, raw, NRRD, NIfTI)
on many MPI ranks, each rank its own bricked subvolume, composited sort-last.
It renders sample-image sets to explore and recolour offline (farm-client
view) and H.264 Matroska videos from XML keyframes. farm-scheduler queues
jobs (ZeroMQ with CURVE, SQLite) and runs them under mpirun or Slurm;
farm-render runs the same jobs directly under mpirun, srun or sbatch.")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # volfarm_<version>_<arch>.deb
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "openmpi-bin, fonts-dejavu-core")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "slurm-client, chromium | www-browser, ffmpeg")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/deploy/debian/prerm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
