// A row with more cells than the header has columns.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a, d, alpha, theta, range;
        0, 100, 0, 0, -170..170;
        0, 100, 90, 0, -170..170, 5;
    }
}

fn main() {}
