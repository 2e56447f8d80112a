//! `cargo xtask`: the study driver.

fn main() {
    println!("tasks: (none yet)");
}
