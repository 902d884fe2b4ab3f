// A header names a column the table does not know.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a, d, alpha, theta, range, offset;
        0, 100, 0, 0, -170..170, 1;
    }
}

fn main() {}
