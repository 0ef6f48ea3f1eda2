headcald(8)

# NAME

headcald - robot measuring-head calibration daemon (BY 5419 C1)

# SYNOPSIS

*headcald* [*--config* _FILE_]

*headcald* *--check-config* [_FILE_]

*headcald* *--version*

# DESCRIPTION

*headcald* calibrates the measuring head of a robot: it plans, for each base axis asked, the
station where the robot's own joint errors do not move the head along that axis, drives the
robot there, reads a linear displacement sensor, turns the end link 180 degrees and reads again.
The half-difference of the two readings is the head's offset from the end-link axis; the
half-sum is the position of that axis relative to the sensor, that is the registration of the
robot to the equipment the sensors are fixed to.

It reads the joint encoders over CAN (SocketCAN, CANopen CiA 406), the sensors over Modbus
(libmodbus, TCP or RTU), and publishes the joint state, the sensor readings, the cycle status,
the plan and the result over LCM. Commands (start, abort, confirm, verify) arrive on its control
socket, from *headcal*(1), and only from members of the operator group; each is logged with
the user, uid and pid the kernel names, and the result records who asked. On LCM, start and
confirm are refused; an abort is obeyed only where *[lcm] commands = abort*. In *lcm* motion
mode every move request is signed with the key of *[motion] key_file* and every move status
checked (docs/security.md), every target is checked against the joint limits before it is
sent, and after every move the daemon waits until the encoders show the robot at the target.
Each result is also stored as one JSON file in the state directory. A check (*headcal verify*)
is a short calibration at the stations of the newest full one, stored as a result of kind
_verify_ with its comparison; the newest result's drift from the first calibration is in the
cycle status (*drift*).

*headcald* is normally started by systemd (*headcald.service*). It logs to standard error with
syslog level prefixes, which journald reads: *journalctl -u headcald*.

# OPTIONS

*--config* _FILE_
	Read the configuration from _FILE_ (default: _/etc/headcal/headcald.conf_).
	See *headcald.conf*(5).

*--check-config* [_FILE_]
	Validate the configuration (_FILE_, or the one given with *--config*), print the
	effective configuration with every default filled in, and exit: 0 when it is valid,
	2 when it is not. Every error names the file and line.

*--version*
	Print the version and exit.

# OPERATORS

The control socket is *[daemon] control_socket* (default _/run/headcald/control_, in the
unit's RuntimeDirectory), mode 0660, group *[daemon] operator_group* (default _headcal_). To
give a user the right to start, abort and confirm calibrations:

	sudo adduser _USER_ headcal

One connection carries one command. It has 2 s to send it, or it is closed; 8 connections are
served at once, and the last free one takes only an abort, so clients that connect and say
nothing cannot keep *headcal abort* out (docs/security.md). User names are looked up off the
daemon's loop: a journal line may name a user by uid until the name is known.

Status, joints, plans and results stay readable by anyone on LCM; the stored results by the
group.

The daemon runs as its own user _headcald_ (the unit's User=), with the operator group as its
group and the group _headcald_, which no person is put in, as a supplementary one. The link
key of *[motion] key_file* is root:headcald 0640 (*headcal keygen* as root writes it so): the
daemon refuses to start with a key the operator group may read, that its group may write, that
others may use, that belongs to anyone but root or the daemon's user, or that is not a regular
file, and the error says what to run (docs/security.md, "Keys"). Never put an operator in
_headcald_.

# SIGNALS

*SIGTERM*, *SIGINT*
	Abort a running cycle safely (retract the probe, stop motion requests), then exit.

*SIGHUP*
	Reload the configuration when idle; refused, with a log line, during a cycle, and when
	the new configuration describes another robot (kinematics, joint count or names). The
	motion mode, its key, the control socket and its group change only with a restart.

# SERVICE MANAGER

With *Type=notify*, *headcald* sends READY=1 once the buses are up and the encoders answer,
STATUS= with the cycle state, WATCHDOG=1 while its event loop and its acquisition thread are
alive, and STOPPING=1 on shutdown. Its acquisition thread runs with SCHED_FIFO and locked
memory: the unit grants CAP_SYS_NICE and CAP_IPC_LOCK and raises LimitRTPRIO and LimitMEMLOCK
for that, and nothing more.

# EXIT STATUS

*0*
	Success.

*1*
	A runtime failure (a bus could not be opened, a fatal fault).

*2*
	A usage or configuration error.

# FILES

_/etc/headcal/headcald.conf_
	The configuration.

_/var/lib/headcal/_
	The state directory: one JSON file per calibration.

_/run/headcald/control_
	The operator's control socket.

_/lib/systemd/system/headcald.service_
	The hardened unit. Local changes belong in a drop-in: *systemctl edit headcald*.

_/usr/share/headcal/examples/_
	Example configurations.

# SEE ALSO

*headcal*(1), *headcald.conf*(5), *headcal-spy*(1), *systemd.exec*(5), *journalctl*(1)
