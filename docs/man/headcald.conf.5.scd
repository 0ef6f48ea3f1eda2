headcald.conf(5)

# NAME

headcald.conf - configuration of the headcal calibration daemon

# SYNOPSIS

_/etc/headcal/headcald.conf_

# DESCRIPTION

One INI file configures *headcald*(8) and *headcal*(1). Sections are written *[name]* or, for a
section that exists once per object, *[kind name]* (for example *[joint q2]*). Keys are
*key = value*; a comment starts with *;* or *#* at the start of a line, or with *;* after a
value.
Key names carry their unit (*\_m*, *\_deg*). Unknown sections and keys are errors, and every
error names the file and the line. *headcald --check-config* validates a file and prints the
effective configuration, defaults included.

# [robot]

*name* = _NAME_
	The robot's name: letters, digits, _\__ or _-_. It names the LCM channels
	(HEADCAL\_<NAME>\_STATUS and so on, in upper case). Required.

*kinematics* = *scara* | *dh*
	The kinematic model. Required.

*l2\_m*, *l3\_m* = _LENGTH_
	SCARA only: the lengths of link 2 (shoulder to elbow) and link 3 (elbow to the end-link
	axis), in metres. Required for *scara*.

# [joint NAME]

One section per joint. SCARA joints are *q1* (prismatic, z), *q2*, *q3* (the arm) and *q4* (the
end link); with *dh* kinematics every joint is described.

*min\_deg*, *max\_deg* (revolute), *min\_m*, *max\_m* (prismatic)
	The joint limits, inclusive. An angle is admissible when angle + k\*360 lies inside.

*error\_deg* (revolute), *error\_m* (prismatic)
	The joint error: a bound for the *patent* and *worst* metrics, one standard deviation for
	*rms*.

*type* = *revolute* | *prismatic*
	*dh* only. Required.

*a\_m*, *alpha\_deg*, *d\_m*, *theta\_deg*
	*dh* only: the Denavit-Hartenberg parameters of the joint.

# [tool]

*x\_m*, *y\_m*, *z\_m*
	The nominal head offset in the end-link frame, in metres (default 0). The calibration
	measures the true *x* and *y*.

*roll\_deg*, *pitch\_deg*, *yaw\_deg*
	The tool frame's orientation in the end-link frame, in degrees (default 0): about the
	fixed x, then y, then z axis (R = Rz(yaw) Ry(pitch) Rx(roll)). Nominal: only
	*headcal export* uses it.

# [export]

What *headcal export* needs to write the tool frame in a controller's flange frame
(_docs/export.md_). The flange frame is given in the end-link frame that the encoders and
the kinematic model define.

*flange\_x\_m*, *flange\_y\_m*, *flange\_z\_m*
	The flange frame's origin in the end-link frame, m (default 0).

*flange\_roll\_deg*, *flange\_pitch\_deg*, *flange\_yaw\_deg*
	The flange frame's axes in the end-link frame, degrees, as in *[tool]* (default 0: the
	identity). A flange whose z points against the end-link z is *flange\_roll\_deg = 180*;
	a flange turned about the end-link axis is *flange\_yaw\_deg*.

*tool\_number* = _N_
	The _N_ of *$TOOL\_DATA[*_N_*]* (kuka) and *UTOOL[*_N_*]* (fanuc), 1 to 99 (default 1);
	*--tool* overrides it.

*tool\_name* = _NAME_
	The ABB tooldata and URDF joint name, an identifier (default *tHeadcal*); *--name*
	overrides it.

*parent\_frame*, *child\_frame* = _NAME_
	The URDF links and the ROS frame ids (defaults *flange* and *headcal\_tool*).

*mass\_kg*, *cog\_x\_m*, *cog\_y\_m*, *cog\_z\_m*
	ABB's load data: the tool's mass (default 0.1 kg; it must be above 0) and centre of
	gravity in the flange frame (default 0).

# [planner]

*metric* = *patent* | *worst* | *rms*
	How the error along the measured axis is computed from the joint errors (default
	*patent*).

*singularity\_margin\_deg* = _ANGLE_
	Keep |sin q3| >= sin(_ANGLE_): away from the stretched and folded poses (default 5).

*reach\_margin\_m* = _DISTANCE_
	Distance kept from full reach and from the inner hole of the workspace (default 0).

*height\_m* = _HEIGHT_
	Height of the measuring plane (*dh*), or q1 at the stations (*scara*) (default 0).

*starts* = _N_
	Multistart count of the numerical planner (default 24).

*seed* = _N_
	Seed of the numerical planner's starts (default 1).

# [cycle]

How a calibration runs. Times in seconds; tolerances per joint kind (*\_deg* revolute, *\_mm*
prismatic).

*mode* = *hold* | *reapproach*
	*hold*: only the end link turns between the two readings; *reapproach*: the arm moves
	away and back before every reading (default *hold*).

*repeats* = _N_
	Pairs of readings per axis (default 3).

*read\_retries* = _N_
	Further attempts when a reading is rejected (default 2).

*sensor\_sigma\_um* = _NOISE_
	Noise of one averaged sensor reading (1 sigma), for the predicted uncertainty, in
	micrometres (default 0.5).

*settle\_tolerance\_deg*, *settle\_tolerance\_mm*, *settle\_speed\_deg\_s*, *settle\_speed\_mm\_s*, *settle\_time\_s*
	The robot has settled when every joint is within the tolerance of its target and
	slower than the speed, both for the time.

*plan\_timeout\_s*, *settle\_timeout\_s*, *probe\_timeout\_s*, *read\_timeout\_s*, *compute\_timeout\_s*
	How long each step may take; past it the cycle stops with a fault.

*target\_sigma\_um* = _SIGMA_
	Stop repeating pairs when the accuracy is reached: with a target above 0, a start that
	does not give its own repeat count takes 2 to *max\_repeats* pairs per axis, and stops an
	axis once both its half-difference and its registration are known to _SIGMA_ (1 sigma,
	micrometres): the larger of the predicted 1 sigma (station Jacobians, joint errors,
	*sensor\_sigma\_um*) and the observed scatter of the pairs over the square root of their
	number. It stops earlier, target not reached, when the prediction's part that repeats do
	not average down (in *hold* mode the arm's joint errors) is above _SIGMA_. The result
	says which (*accuracy.reached*, and per axis *stop*: *target*, *max-repeats* or *floor*).
	0 (the default): always *repeats* pairs.

*max\_repeats* = _N_
	With *target\_sigma\_um*: pairs per axis at most (2 to 100, default 10).

*extend\_while\_settling* = *yes* | *no*
	*yes*: at a station, extend the probe as soon as the encoders are within the settle
	tolerance, while the settle window runs, instead of after it; the reading still waits
	for both the window and the extension. Only where the sensor and its fixture allow the
	probe out while the arm comes to rest (its last hundredths of a degree). An abort or a
	fault in that time retracts the probe (default *no*).

# [motion]

*mode* = *lcm* | *manual*
	*lcm*: move requests to the robot controller over LCM, answered by move status;
	*manual*: the daemon publishes the target, the operator jogs the robot there and
	confirms (*headcal confirm*), and the daemon checks its encoders first (default *lcm*).

*move\_timeout\_s*, *confirm\_timeout\_s*
	A move must be done, or the operator must confirm, within this.

*confirm\_tolerance\_deg*, *confirm\_tolerance\_mm*
	Manual mode: a confirm is accepted with every joint this close to the target.

*approach\_mm* = _DISTANCE_
	The approach pose lies this far from the station along the axis.

*key\_file* = _FILE_
	*lcm* mode: the key of the authenticated link to the robot controller (*headcal keygen*
	_FILE_ writes one; the controller's bridge holds the same). Every move request is signed
	with it and every move status must carry its tag, the daemon's session and the seq
	waited for (docs/security.md). Refused when other users may read it. In *lcm* mode
	without a key the daemon does not start.

*authenticate* = *yes* | *no*
	*no* sends and takes unsigned move messages: anyone on the LCM network can then move
	the robot. The daemon says so at start and in every status message (default *yes*).

# [daemon]

*state\_dir* = _DIR_
	Where the results are stored, one JSON file per calibration (default
	_/var/lib/headcal_, the unit's StateDirectory).

*log\_level* = *err* | *warning* | *notice* | *info* | *debug*
	The lowest level logged (default *info*).

*joints\_hz*, *status\_hz*
	Rates of the joint state and of the cycle status on LCM (defaults 50 and 10 Hz).

*control\_socket* = _PATH_
	The operator's socket: *headcal start*, *abort* and *confirm* (default
	_/run/headcald/control_, the unit's RuntimeDirectory). Created mode 0660.

*operator\_group* = _GROUP_
	The group (name or number) whose members may use the control socket (default
	_headcal_). *sudo adduser* _USER_ *headcal* gives a user the right.

*encoder\_timeout\_s*, *stall\_ms*, *lcm\_ring\_slots*
	Start-up wait for the encoders, the silence after which the acquisition thread counts
	as stalled (the watchdog stops being fed), and the publisher queue length (64). Each
	slot holds the largest message the daemon publishes, sized from the robot's joint count
	(16 KiB for 4 or 6 joints); with memory locked the whole queue is resident.

# [lcm]

*url* = _URL_
	LCM provider URL; empty: *LCM_DEFAULT_URL* or LCM's default.

*ttl* = _N_
	Multicast TTL; 0 (the default) keeps the messages on this host.

*commands* = *none* | *abort*
	What the COMMAND channel may still do: *none* (the default) refuses every command
	there; *abort* obeys an abort there (a stop button on an HMI that speaks LCM). Start and
	confirm are taken only on the control socket.

# [can] and [encoder JOINT]

The CAN bus (SocketCAN interface, SYNC period, heartbeat and SDO timeouts, the real-time
priority and CPU of the acquisition thread) and one *[encoder* _JOINT_*]* section per joint
with an encoder: a CiA 406 CANopen node (*node\_id*, *tpdo*, *counts\_per\_rev* or
*counts\_per\_m*, *multiturn*, *direction*, *offset\_deg* or *offset\_m*), or a raw frame
(*can\_id*, *byte\_offset*, *width\_bits*, *endian*, *signed*).

# [modbus NAME] and [sensor NAME]

Each *[modbus* _NAME_*]* section is a bus: *type* = *tcp* (*host*, *port*) or *rtu*
(*device*, *baud*, *parity*, *data\_bits*, *stop\_bits*, *rs485*), with timeouts, retries
and reconnect back-off. Each *[sensor* _NAME_*]* section is a displacement sensor on a bus:
*bus*, *unit\_id*, the register (*register*, *address*, *type*, *word\_order*, *scale*,
*offset\_m*), the base *axis* it measures along and its *direction*, its stroke, an optional
probe *extend\_coil* and *in\_range\_input*, and the averaging (*samples*,
*spread\_limit\_m*, *sample\_interval\_ms*).

*probe\_state* = _ADDRESS_
	The bit that reads 1 while the probe is extended (needs *extend\_coil*). With it, an
	extend or a retract is done only when the bit has been read back equal to what was
	asked; a probe not read back within *probe\_timeout\_ms* is a probe fault naming the
	sensor, and after a retraction that was not read back nothing moves.

*probe\_state\_kind* = *input* | *coil*
	Where *probe\_state* is read: a discrete input (function 2; the default) or a coil
	(function 1; not *extend\_coil* itself).

*probe\_timeout\_ms* = _MS_
	How long *probe\_state* may take to follow the coil, in ms (default 2000). Keep it, with
	*extend\_settle\_ms*, below *[cycle]* *probe\_timeout\_s*.

# [verify]

The defaults of *headcal verify*, a short check that the last full calibration still holds,
and the control limits of *headcal history*. The daemon reads the check's keys (a reload
takes them); *headcal history* reads *limit\_um* from *--config* _FILE_ (or from the
default file when it is given no *--state-dir*).

*pairs* = _N_
	Reading pairs per axis of a check, 1 to 100 (default 1; *--pairs*).

*tolerance\_um* = _T_
	What each quantity of a check may differ from the calibration, in micrometres; 0 (the
	default) means _k_ times the combined predicted 1 sigma of the check and the
	calibration, _k_ such that a check of an unchanged cell fails with a probability of
	at most 0.3 % as a whole when the predicted sigmas hold (3.37 for four quantities,
	3.17 for two; *headcal*(1)) (*--tolerance-um*).

*axes* = *calibration* | *x* | *y* | *x,y*
	The axes a check measures (default *calibration*: those the calibration measured;
	*--axes*). An axis the calibration did not measure is refused.

*limit\_um* = _L_
	*headcal history*'s control limits: the first calibration's value +- _L_ micrometres;
	0 (the default) means +- 3 times the combined predicted 1 sigma. The daemon flags the
	newest result against the same limits in the cycle status (*drift*).

*headcald --check-config* prints every key of these sections with its value and default;
_/usr/share/headcal/examples/_ shows them in use.

# EXAMPLE

The worked example of the method, a SCARA with 300 mm and 200 mm links:

```
[robot]
name = scara1
kinematics = scara
l2_m = 0.30
l3_m = 0.20

[joint q2]
min_deg = -140
max_deg = 140
error_deg = 0.01

[joint q3]
min_deg = -150
max_deg = 150
error_deg = 0.01

[planner]
metric = patent
singularity_margin_deg = 5
```

More examples are in _/usr/share/headcal/examples/_.

# SEE ALSO

*headcald*(8), *headcal*(1)
