//! Build script: points rosrust's message generator at the vendored `.msg` files in
//! `msg/`, so that `rosrust::rosmsg_include!` needs no ROS installation.

fn main() {
    let manifest_dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let msg_path = std::path::Path::new(&manifest_dir).join("msg");
    println!("cargo:rustc-env=ROSRUST_MSG_PATH={}", msg_path.display());
    println!("cargo:rerun-if-changed=msg");
    println!("cargo:rerun-if-changed=build.rs");
}
