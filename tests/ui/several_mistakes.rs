// Every mistake is reported in one pass, each on its own cell.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a, d, alpha, theta, beta, range;
        0, 100, 0, 0, _, 170..-170;
        0, 0, 45, 0, 0.5, -170..170;
        0, 0, 0, 200, _, -170..170;
    }
    tool: 0, 0, 15;
}

fn main() {}
