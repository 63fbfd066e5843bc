//! No matching adapter: a clear error, no panic, no hang (its own test binary, since
//! it sets the process environment).

#[test]
fn no_matching_adapter_is_an_error_that_says_what_to_do() {
    std::env::set_var("DEFORM_GPU_ADAPTER", "no-such-adapter-anywhere");
    let e = deform_mpm_gpu::probe_adapter().unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("no GPU adapter found") && m.contains("no-such-adapter-anywhere"),
        "{m}"
    );
    assert!(
        m.contains("mesa-vulkan-drivers") && m.contains("--device cpu"),
        "{m}"
    );
}
