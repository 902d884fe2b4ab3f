// Degrees written under `rad`: a joint limit of 360 rad would be 57 turns.
calib_macros::robot! {
    pub struct Arm;
    units: mm, rad;
    table {
        a,   d,      alpha,              theta, range;
        0,   142.65, 0,                  0,     -360..360;
        510, 0,      1.5707963267948966, 0,     -1.48..4.62;
    }
}

fn main() {}
