# Every intruder present, sampled at the intruder rate (simulated time). Frame "bed".
# Each state carries its id (Engine ids: 0, 1, ... in the order of the requests, the scene's
# list first); an id is never reused within a run.
Header header
IntruderState[] intruders
