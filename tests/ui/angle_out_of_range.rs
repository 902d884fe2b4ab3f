// Nominal angles lie in [-180, 180] degrees.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a, d, alpha, theta, range;
        0, 100, 0, 270, -170..170;
    }
}

fn main() {}
