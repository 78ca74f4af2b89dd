"""Training setup that depends on the machine."""


def test_auto_precision_takes_bf16_only_where_the_cpu_computes_it(tmp_path):
    from tokf.training.fit import cpu_precision

    amx, avx2 = tmp_path / "amx", tmp_path / "avx2"
    amx.write_text("flags\t\t: fpu sse2 avx2 avx512f avx512_bf16 amx_bf16 amx_tile\n")
    avx2.write_text("flags\t\t: fpu sse2 avx2 fma\n")
    assert cpu_precision(amx) == "bf16-mixed"
    assert cpu_precision(avx2) == "32-true"
    assert cpu_precision(tmp_path / "missing") == "32-true"
