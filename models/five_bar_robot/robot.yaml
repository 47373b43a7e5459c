# Loop closure of robot.urdf (convention of Gepetto/example-parallel-robots): the effector frame of
# leg 1 is welded (6d) to the end of leg 2; the two base joints are the motors.
closed_loop: [['closedloop1_A', 'closedloop1_B']]
type: ['6d']
name_mot: ['mot1', 'mot2']
