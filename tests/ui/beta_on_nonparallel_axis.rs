// Beta is for nominally parallel consecutive axes; alpha1 = 90 deg is not.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a, d, alpha, theta, beta, range;
        0, 100, 0, 0, _, -170..170;
        0, 0, 90, 0, 0, -170..170;
    }
}

fn main() {}
