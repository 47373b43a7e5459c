# Loop closures of double_watt.urdf (convention of Gepetto/example-parallel-robots)
closed_loop: [['closedloop1_A', 'closedloop1_B'], ['closedloop2_A', 'closedloop2_B'], ['closedloop3_A', 'closedloop3_B']]
type: ['6d', '6d', '6d']
name_mot: ['1']
