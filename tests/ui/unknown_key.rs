// A statement key the macro does not know.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    gravity: 0, 0, -9.81;
}

fn main() {}
