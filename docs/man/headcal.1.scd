headcal(1)

# NAME

headcal - plan, run and inspect measuring-head calibrations

# SYNOPSIS

*headcal* _COMMAND_ [_OPTIONS_]

*headcal* *--help* | *--version*

# DESCRIPTION

*headcal* is the command-line front end of *headcald*(8). It plans calibration stations from a
configuration, sends commands to the daemon over its control socket, follows its progress,
and shows stored results. *headcal --help* lists the commands this build has; *headcal* _COMMAND_ *--help*
describes each.

# COMMANDS

*plan* *--config* _FILE_ [*--axis* _x_|_y_] [*--json*] [*--plot* _FILE_]
	Find the measuring stations on the base axes: where the error along the axis caused by
	the joint errors is smallest, within the joint limits and margins. The error is that of
	the measuring point: the end-link axis's point level with the head (*[tool]* z_m from
	the flange; JSON head_height_m), whose error the half-sum of a pair carries. Prints a
	report, or JSON with *--json*; *--plot* draws the error along each axis (.png or .svg).
	Stations that tie with the optimum are listed, at most 16 per axis; when more tie, the
	report says how many were found and not listed (JSON equivalent_found and
	equivalent_omitted). Exit status 3 when an axis has no reachable station.

*map* *--config* _FILE_ *--plot* _FILE_ [*--grid* _N_]
	Draw the axis error over the reachable workspace (.png or .svg). For a DH chain
	(*kinematics = dh*) the plane is the measuring height, with the end-link axis vertical,
	and the figure also shows the error along each base axis on that axis, every branch of
	stations, the planner's optimum and worst point. Exit status 1 for a chain whose first
	revolute joint does not turn the arm about the base z axis.

*accuracy* *--config* _FILE_ [*--trials* _N_] [*--seed* _S_] [*--json*] [*--plot* _FILE_] [*--offsets-deg* _SIGMA_]
	Predict how accurate a calibration will be: a Monte Carlo of the whole measurement
	(stations from the planner, readings through the sensor model, the daemon's own
	evaluation) under the error model of the *[accuracy]* section, for the optimum, the
	worst point and the middle of the admissible stretch, in hold and reapproach modes, and
	the classic 4-point method for comparison. *--offsets-deg* adds constant joint offsets
	of that sigma. SCARA robots and DH chains (a chain's per-move joint errors are its
	*[joint N]* *error_deg*, or *[accuracy]* *move_sigma_chain_deg* for every revolute
	joint). Exit status 3 when an axis is unreachable, 2 for a config error. When the
	4-point poses cannot be reached on the robot, its row is left out and the output says
	why.

*start* [*--axes* _x,y_] [*--repeats* _N_] [*--mode* _hold_|_reapproach_] [*--wait*] [*--socket* _PATH_]
	Start a calibration of the given axes (default: the configured ones), with _N_ pairs of
	readings per axis. In _hold_ mode only the end link turns between the two readings; in
	_reapproach_ mode the arm moves away and back. *--wait* follows it to its end on the
	same connection (exit 0 when a result was stored). When the daemon goes away before the
	end (killed, crashed, restarted by systemd: the connection closes and its process is
	gone), *--wait* says so, waits up to 5 s for a new instance on the socket and says
	whether one listens, and exits 75: the calibration did not finish and nothing of it is
	stored half-way (a result is written whole at its end or not at all; *results* lists
	what is stored; when the last state was _storing_, the result may have been stored
	whole just before, and it says so); a new instance knows nothing of it, and its first start retracts every
	probe before anything moves. Only members of the daemon's operator group may start,
	abort or confirm (see *OPERATORS* below).

*abort* [*--socket* _PATH_]
	Abort the running calibration: the daemon retracts the probe, stops motion and returns
	to idle.

*confirm* [*--socket* _PATH_]
	In manual motion mode, confirm that the robot has been jogged to the published target.
	The daemon checks the encoders before it reads.

*keygen* _FILE_
	Write a new random key for the authenticated link between *headcald* and the robot
	controller: 64 hexadecimal digits, never over an existing file. Where the group
	*headcald* exists (the daemon's own, which the package creates and no person is put in)
	and may be given, that is, as root, the file gets that group and mode 0640: the daemon
	may read it and the operators (group *headcal*) may not. Otherwise it is the owner's
	alone, mode 0600. *headcald* and *headcal sim* refuse a key file that is not a regular
	file, belongs to anyone but root or their own user, is writable by its group, is open to
	others, or is readable by *[daemon] operator_group*; the error says what to run. Name it
	in *[motion] key_file* and give the same bytes to the controller's bridge.

*status*
	Print the daemon's cycle state once (over LCM: anyone may read it).

*watch*
	Follow the cycle live, with a progress bar (over LCM: anyone may), to its end: exit 0
	when it stored a result, 1 when it stopped on a fault, 75 when the daemon restarted
	before the end (the new instance's idle status under another request), 1 when no
	status comes for 15 s (a daemon that stopped and does not come back).

*results*
	List the stored results, oldest first; the last column, KIND, says what each is: a
	*calibration*, a check (*verify-pass*, *verify-FAIL*) or a *replay*.

*show* [_ID_|*latest*]
	Show one stored result; a check names its reference and verdict, a replay the result it
	re-solved.

*export* [*--config* _FILE_] [*--state-dir* _D_] *--format* _FORMAT_ [*--tool* _N_] [*--name* _NAME_] _ID_|*latest*
	Write a stored calibration's tool frame (the calibrated head offset, with the nominal
	*[tool] z\_m* and orientation) in one controller's flange frame and convention, to
	stdout. _FORMAT_: *kuka* (*$TOOL\_DATA[*_N_*]*, mm, deg, A about z, B about y, C about
	x), *abb* (a *PERS tooldata*, mm, quaternion q1 = w), *fanuc* (*UTOOL[*_N_*]* X Y Z W P
	R, mm, deg, fixed axes), *ur* (*p[x, y, z, rx, ry, rz]*, m, rotation vector), *urdf* (a
	fixed joint, m, rpy), *ros* (a static transform in YAML, m, quaternion x y z w) or
	*json*. Every output opens with a comment in its own syntax naming the calibration id,
	the robot, the date, the units and convention and the 1 sigma of each coordinate. The
	mapping from the end-link frame to the flange frame is the config's *[export]* section
	(_docs/export.md_); without *--config* the default config is read when it exists, else
	the identity is used. Exit status 3 when the result did not solve the head offset.

*replay* [*--config* _FILE_] [*--state-dir* _D_] [*--json*] [*--store*] _ID_|*latest*|_RESULT.json_|_LOG.lcm_
	Re-solve a calibration from the readings it recorded, with this config's sensor
	decoding (*scale*, *offset\_m*, *direction*), kinematics and joint errors, by the
	daemon's own evaluation; print every stored quantity beside the replayed one and their
	difference (*--json*: as JSON). With the config the result was made with the two agree
	to 1e-12. A result is never changed: *--store* saves the replay as a new result with
	*replay\_of* naming the old one. From an *lcm-logger* log every *result\_t* message is
	replayed; a log keeps raw counts rounded to a count and only each axis's first joint
	angles, so a replay of a log agrees only to that rounding.

*sim* *--config* _FILE_
	Run a simulated cell (encoders on CAN, sensors on Modbus TCP, a controller on LCM) for
	the configured robot, a SCARA or any DH chain.

*demo*
	Run a whole calibration against a simulated cell and print the result beside the truth.
	*--config* _examples/arm6-cell.conf_ is a six-joint arm's cell.

*verify* [*--pairs* _N_] [*--tolerance-um* _T_] [*--axes* _x,y_] [*--quiet*] [*--socket* _PATH_]
	Ask the daemon for a short check that the last full calibration still holds: _N_ pairs of
	readings per axis (default *[verify] pairs*, 1) at that calibration's stations, in its
	measuring mode, each quantity (the head offset _tx_, _ty_, the registration of each
	sensor; with one axis, the head offset's component along it) compared with the
	calibration. It passes when every difference is within _T_ micrometres (default
	*[verify] tolerance_um*; 0 or unset: _k_ times the combined predicted 1 sigma of the
	check and the calibration, _k_ chosen so that a check of an unchanged cell, all its
	quantities together, fails with a probability of at most 0.3 % when the predicted
	sigmas hold (Gaussian errors of those sigmas; exactly 0.3 % for independent quantities,
	less for correlated ones such as _tx_ and the registration of the same axis): 3.37 for
	the four quantities of a two-axis check, 3.17 for the two of a one-axis check; see
	docs/verify.md). The axes default to *[verify] axes* (the calibration's). The
	daemon refuses a check when the stations it plans now differ from the calibration's
	(the configuration changed: calibrate again). The check is stored and published as a
	result of kind _verify_, with the differences, the tolerances and the verdict; the
	command prints them. Exit status 0 passed, 4 out of tolerance, otherwise as *start*.
	The robot moves: only members of the operator group may ask. *headcal-verify.timer*
	runs it periodically (shipped disabled).

*history* [*--state-dir* _DIR_] [*--since* _DATE_] [*--json*] [*--plot* _FILE_]
	List the stored calibrations and checks over time (read from the state directory; the
	daemon need not run), each quantity with its value and predicted 1 sigma. Each is held
	against the control limits of the first calibration: its value +- 3 times the combined
	1 sigma of the two, or +- *[verify] limit_um* when set. A value outside them is marked
	with *\** and the row flagged DRIFT; *headcal status* and the cycle status on LCM
	(*drift*) say the same of the newest result. *--since* _DATE_ (UTC: _YYYY-MM-DD_ or
	_YYYY-MM-DDTHH:MM[:SS]Z_) leaves out older results, not the first calibration's limits.
	*--json* prints an object: _baseline_ (the first calibration's id), _limit_m_ (null:
	sigma-based) and _results_, each with _id_, _utime_, _date_, _kind_ (_calibration_,
	_verify_, or _replay_ with _replay_of_), _baseline_, (for a check) _reference_ and _passed_, _quantities_ (_name_, _value_m_, _sigma_m_, _lower_m_,
	_upper_m_, _within_) and _drift_ (the names outside the limits). *--plot* draws each
	quantity's deviation from the first calibration over time with 1 sigma error bars and
	the control limits (.png or .svg).

# OPERATORS

*start*, *abort*, *confirm* and *verify* talk to the daemon's control socket, *[daemon] control_socket*
(default _/run/headcald/control_; *--socket* overrides it), which only members of
*[daemon] operator_group* (default _headcal_) may open. To let a user start calibrations:

	sudo adduser _USER_ headcal

and log in again. The daemon records who asked in every result (*requested_by*). When the
daemon answers "too many connections" (its slots held by clients that have not sent their
request, which it closes after 2 s), these commands try again for 3 s before they fail.

# EXIT STATUS

*0*
	Success.

*1*
	A runtime failure.

*2*
	A usage or configuration error.

*3*
	The job cannot be done, for example an axis with no reachable station.

*4*
	*verify*: the check is out of tolerance (the calibration no longer holds).

*75*
	The daemon went away (EX_TEMPFAIL: run it again). Nothing of the calibration is stored
	half-way. Exactly when, for each command:
	*start*, *verify*, *abort*, *confirm*: the control connection ended before the
	daemon's answer and its process exited (within 2 s); *start --wait* and *verify* also
	when it ended after the answer, before the calibration or check ended, and the
	process is gone (killed, crashed, stopped or restarted), whether or not a new instance
	listens within the 5 s they wait for one. A connection that ends while the process
	still runs (or its pid is unknown) gives 1.
	*watch*: only when the daemon restarted: after a busy status, an idle status of
	another request (the new instance). A daemon that stops and does not come back gives
	1, after 15 s without a status ("no status from headcald for 15 s").

*77*
	Not allowed (EX_NOPERM): the user is not a member of the operator group that may use
	the control socket. The message names the socket, the group and how to join it.

# ENVIRONMENT

*LCM_DEFAULT_URL*
	The LCM network to use when the configuration names none.

# SEE ALSO

*headcald*(8), *headcald.conf*(5), *headcal-spy*(1)
