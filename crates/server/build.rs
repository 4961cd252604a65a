//! Rebuilds the crate when the dashboard's files change: they are compiled in.

fn main() {
    println!("cargo:rerun-if-changed=../../web");
}
