"""The (d) line amplitudes of validate --bodies ffrf: a least-squares fit recovers known lines from a short record."""
import numpy as np

from exudyn_drive.crosscheck.ffrf_table import line_amplitudes


def test_line_amplitudes_recover_known_lines_from_a_record_of_a_non_integer_number_of_periods():
    # reference values: the amplitudes put into the synthetic signal (1270 N, 525 N, 34 N at 1, 2, 3 x 1151.6 Hz
    # on 104.6 kN, about the steady-rolling gear force with k_G varying by 5 %), 17.8 ms at 100 kHz: 20.5 periods
    f, t = 1151.6, np.arange(1780) * 1e-5
    amps = {1: 1270.0, 2: 525.0, 3: 34.0}
    F = 104.6e3 + sum(a * np.cos(2 * np.pi * k * f * t + 0.3 * k) for k, a in amps.items())
    got = line_amplitudes(t, F, f)
    for k, a in amps.items():
        assert abs(got[k] - a) < 1e-6 * a
    # an FFT bin of the same record misses the first line by more than a per cent (the line falls between bins)
    A = 2.0 * np.abs(np.fft.rfft(F - F.mean())) / F.size
    fb = np.fft.rfftfreq(F.size, 1e-5)
    assert abs(A[np.argmin(abs(fb - f))] - amps[1]) > 0.01 * amps[1]
