# The passage supervisor's decision answering the sim's state of one control period
# (/supervisor/segment, every period). header.stamp is the time of the state it answers
# (step k = stamp / dt); frame_id is "world". Every number is float64 as the supervisor
# computed it, so a controller rebuilds exactly the motion the supervisor chose.

std_msgs/Header header

uint8 PHASE_WAIT=0      # before the start (supervisor.start_delay)
uint8 PHASE_ACQUIRE=1   # taking and fitting a fresh guide line for the next passage
uint8 PHASE_APPROACH=2  # moving to the passage's start, above the tissue
uint8 PHASE_DESCEND=3   # going down to the passage's depth
uint8 PHASE_CUT=4       # cutting along the guide line
uint8 PHASE_RETREAT=5   # lifting the knife out of the meat (then back above the start)
uint8 PHASE_DONE=6      # every link is cut: the run is over
uint8 PHASE_FAILED=7    # the run is over without separation

uint8 phase
uint32 passage   # the current passage, from 1; 0 before the first
float64 depth    # m, the current passage's nominal knife height z (world); 0 before the first
bool pulling     # the pulling arm pulls (false once the last link is cut, and at the end)
KnifeMotion motion  # the knife's current motion
