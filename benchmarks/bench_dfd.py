"""DFD analysis of one realisation of the paper case (simulation excluded): spectrogram +
Wk weighting + ridge tracking + band, against scipy.signal.spectrogram + argmax peak picking
(the plain alternative, no tracking) on the same signal.

Run: python benchmarks/bench_dfd.py
"""

import numpy as np
import scipy.signal
from _common import best_of, machine

import ridebands as rb
from ridebands import comfort, timefreq
from ridebands.scenario import Scenario


def main():
    sc = Scenario()
    r = rb.simulate(rb.half_car_model(sc.vehicle), sc.time_grid(), sc.wheel_inputs())
    z = r.outputs[0]

    def ours():
        S = timefreq.spectrogram(z, sc.fs, speed=sc.motion.v)
        return timefreq.track_band(S)

    def plain():
        f, t, P = scipy.signal.spectrogram(z, sc.fs, nperseg=2000, noverlap=1900, nfft=16384)
        P = P * comfort.weighting_magnitude("Wk", f)[:, None] ** 2
        sel = (f >= 0.5) & (f <= 20)
        return f[sel][np.argmax(P[sel], axis=0)]

    t_ours, band = best_of(ours, repeat=5)
    t_plain, peaks = best_of(plain, repeat=5)
    print(f"machine: {machine()}")
    print(f"ridebands dfd analysis (STFT + Wk + Viterbi ridge + band) {t_ours:.3f} s "
          f"(target <= 1 s)")
    print(f"scipy spectrogram + Wk + argmax peak                      {t_plain:.3f} s "
          f"(ratio {t_ours / t_plain:.1f}x)")
    jumps_ours = int(np.sum(np.abs(np.diff(band.f_peak)) > 1.0))
    jumps_plain = int(np.sum(np.abs(np.diff(peaks)) > 1.0))
    print(f"slice-to-slice jumps > 1 Hz: ridge {jumps_ours}, argmax {jumps_plain}")


if __name__ == "__main__":
    main()
