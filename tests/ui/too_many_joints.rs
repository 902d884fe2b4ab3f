// More joints than the macro supports.
calib_macros::robot! {
    pub struct Snake;
    units: mm, deg;
    table {
        a, d, alpha, theta, range;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
        10, 0, 0, 0, -90..90;
    }
}

fn main() {}
