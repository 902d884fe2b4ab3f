// Joint types are `R` (revolute) and `P` (prismatic).
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        type, a, d, alpha, theta, range;
        R, 0, 100, 0, 0, -170..170;
        S, 0, 100, 90, 0, -170..170;
    }
}

fn main() {}
