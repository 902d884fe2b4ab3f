// Millimetres written under `units: m`: a 510 m link is beyond the 20 m bound on lengths.
calib_macros::robot! {
    pub struct Arm;
    units: m, deg;
    table {
        a,   d,       alpha, theta, range;
        0,   0.14265, 0,     0,     -360..360;
        510, 0,       90,    0,     -85..265;
    }
}

fn main() {}
