"""Speech: the voices of the agents, their words' times and audio, and lip sync.

Between the front end and the timeline: the scheduler asks `Speech.say` (synth.py) how
long each `speak` lasts and when its words begin; the bake mixes the utterances' audio
into the presentation's WAV (mixer.py) and turns their phonemes into mouth shapes
(visemes.py). espeak.py is the ctypes binding to eSpeak NG; voices.py picks the voices;
estimate.py is the fallback timing when the library is missing. Imports numpy, the
diagnostics, the front end's model and mpmlc.records (the dataclass decorator) only.
"""

# eSpeak NG's library (speak_lib.h's soname) and espeakRATE's documented range (words per
# minute); here rather than in espeak.py so that a run that speaks through no engine
# (none declared, or MPMLC_ESPEAK=none) does not import the ctypes binding for them
DEFAULT_LIBRARY = "libespeak-ng.so.1"
MIN_RATE = 80
MAX_RATE = 450
