//! Builds the C++ shim (src/shim.cpp) against orocos KDL and kdl_parser.
//!
//! `orocos-kdl` is found with pkg-config. Debian's `kdl_parser.pc` is unusable
//! (it requires pluginlib.pc and has a literal `\${prefix}`), so kdl_parser and
//! the headers it includes are located directly in the usual include and
//! library folders (extra ones can be given in `KDL_SHIM_INCLUDE_DIRS` and
//! `KDL_SHIM_LIB_DIRS`, colon-separated). Every missing piece fails the build
//! with the Debian package that provides it.

use std::env;
use std::path::PathBuf;

/// A header the shim includes (directly or through kdl_parser.hpp), and its Debian package.
const HEADERS: &[(&str, &str)] = &[
    ("kdl/chainjnttojacsolver.hpp", "liborocos-kdl-dev"),
    ("kdl_parser/kdl_parser.hpp", "libkdl-parser-dev"),
    ("urdf_model/model.h", "liburdfdom-headers-dev"),
    ("tinyxml2.h", "libtinyxml2-dev"),
    ("tinyxml.h", "libtinyxml-dev"),
    ("Eigen/Core", "libeigen3-dev"),
];

fn split_dirs(var: &str) -> Vec<PathBuf> {
    println!("cargo:rerun-if-env-changed={var}");
    env::var_os(var)
        .map(|v| env::split_paths(&v).collect())
        .unwrap_or_default()
}

fn find_in(dirs: &[PathBuf], file: &str) -> Option<PathBuf> {
    dirs.iter().find(|d| d.join(file).exists()).cloned()
}

fn main() {
    println!("cargo:rerun-if-changed=src/lib.rs");
    println!("cargo:rerun-if-changed=src/shim.cpp");
    println!("cargo:rerun-if-changed=include/shim.h");

    let kdl = pkg_config::Config::new()
        .atleast_version("1.4")
        .probe("orocos-kdl")
        .unwrap_or_else(|e| {
            panic!(
                "kdl_shim: orocos KDL not found by pkg-config ({e}). \
                 On Debian/Ubuntu: apt-get install -y --no-install-recommends \
                 liborocos-kdl-dev libkdl-parser-dev libeigen3-dev pkg-config"
            )
        });

    let mut include_dirs = split_dirs("KDL_SHIM_INCLUDE_DIRS");
    include_dirs.extend(kdl.include_paths.iter().cloned());
    include_dirs.extend(
        ["/usr/include", "/usr/local/include", "/usr/include/eigen3"]
            .iter()
            .map(PathBuf::from),
    );
    let mut needed_dirs = Vec::new();
    for (header, package) in HEADERS {
        match find_in(&include_dirs, header) {
            Some(dir) => {
                if !needed_dirs.contains(&dir) {
                    needed_dirs.push(dir);
                }
            }
            None => panic!(
                "kdl_shim: header <{header}> not found in {include_dirs:?}. \
                 On Debian/Ubuntu: apt-get install -y --no-install-recommends {package} \
                 (or set KDL_SHIM_INCLUDE_DIRS)"
            ),
        }
    }

    let mut lib_dirs = split_dirs("KDL_SHIM_LIB_DIRS");
    lib_dirs.extend(kdl.link_paths.iter().cloned());
    let multiarch = format!(
        "/usr/lib/{}-linux-gnu",
        env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default()
    );
    lib_dirs.extend(
        [
            multiarch.as_str(),
            "/usr/lib",
            "/usr/local/lib",
            "/usr/lib64",
        ]
        .iter()
        .map(PathBuf::from),
    );
    let Some(parser_dir) = find_in(&lib_dirs, "libkdl_parser.so") else {
        panic!(
            "kdl_shim: libkdl_parser.so not found in {lib_dirs:?}. \
             On Debian/Ubuntu: apt-get install -y --no-install-recommends libkdl-parser-dev \
             (or set KDL_SHIM_LIB_DIRS)"
        )
    };
    println!("cargo:rustc-link-search=native={}", parser_dir.display());
    println!("cargo:rustc-link-lib=kdl_parser");

    cxx_build::bridge("src/lib.rs")
        .file("src/shim.cpp")
        .includes(needed_dirs.iter().map(PathBuf::as_path))
        .std("c++17")
        .flag_if_supported("-Wno-deprecated-declarations")
        .flag_if_supported("-Wno-deprecated-copy")
        .flag_if_supported("-Wno-ignored-attributes")
        .compile("kdl_shim_cpp");
}
