// Radians written under `deg`: an alpha of 1.5708 is pi/2, not 1.57 degrees.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a,   d,      alpha,  theta, range;
        0,   142.65, 0,      0,     -360..360;
        510, 0,      1.5708, 0,     -85..265;
    }
}

fn main() {}
