"""The Python re-implementation of the series.csv number format, against fixed cases
written out by hand from Rust's `{}` / `{:e}` rules."""

from conftest import rust_display, rust_exp, series_num


def test_rust_display_cases():
    assert rust_display(1.0) == "1"
    assert rust_display(-0.0) == "-0"
    assert rust_display(0.1) == "0.1"
    assert rust_display(2.5e-4) == "0.00025"
    assert rust_display(123456.0) == "123456"
    assert rust_display(1e21) == "1000000000000000000000"
    assert rust_display(0.30000000000000004) == "0.30000000000000004"


def test_rust_exp_cases():
    assert rust_exp(1.5e-5) == "1.5e-5"
    assert rust_exp(1e-7) == "1e-7"
    assert rust_exp(-2.3456e20) == "-2.3456e20"
    assert rust_exp(1e15) == "1e15"


def test_series_num_switches_at_the_documented_bounds():
    assert series_num(0.0) == "0"
    assert series_num(1e-4) == "0.0001"
    assert series_num(9.99e-5) == "9.99e-5"
    assert series_num(1e15) == "1e15"
