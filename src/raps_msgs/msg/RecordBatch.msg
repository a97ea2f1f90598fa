# The step messages one node published since its previous batch, handed to the recorder in one
# message (docs/DESIGN.md, "Recording"). The recorder writes each message unchanged into the bag on
# its own topic, stamped with its own header stamp; this topic itself is plumbing and not recorded.

std_msgs/Header header   # stamp: the newest message in the batch (sim time)

string[] topics          # the topic each message was published on, relative to the node's namespace
uint32[] sizes           # size of each message's CDR bytes [bytes]
uint8[] data             # the messages' CDR bytes (each with its encapsulation header), concatenated
