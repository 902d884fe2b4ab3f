//! Compile errors of `robot!`: one trybuild case per mistake, expected messages checked in
//! beside them (`tests/ui/*.stderr`; regenerate deliberately with `TRYBUILD=overwrite`).

#[test]
fn robot_macro_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("ui/*.rs");
}
