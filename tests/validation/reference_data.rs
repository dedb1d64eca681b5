//! The in-repo copy of the reference data must match `shared/` when it is present.

#[test]
fn copy_of_reference_data_is_current() {
    easd_tests::assert_copy_is_current("validation-data.json", easd_tests::validation_data());
}
