# Loop closure of four_bar.urdf (convention of Gepetto/example-parallel-robots)
closed_loop: [['closedloop1_A', 'closedloop1_B']]
type: ['6d']
name_mot: ['1']
