/*
 * tables.c - the real library's enums the fake needs by name: ULError (names
 * for FAKE_ULDAQ_FAIL, messages for ulGetErrMsg) and Range (names for the
 * configuration and the log, limits for checking and scaling values).
 */
#include <string.h>

#include "fake_uldaq.h"

/* ULError names (for FAKE_ULDAQ_FAIL) and the real library's messages (for
 * ulGetErrMsg, from its ErrorMap.cpp), indexed by code. */
const struct ul_error errors[] = {
	{"NO_ERROR", "No error has occurred"},
	{"UNHANDLED_EXCEPTION", "Unhandled internal exception"},
	{"BAD_DEV_HANDLE", "Invalid device handle"},
	{"BAD_DEV_TYPE", "This function cannot be used with this device"},
	{"USB_DEV_NO_PERMISSION", "Insufficient permission to access this device"},
	{"USB_INTERFACE_CLAIMED", "USB interface is already claimed"},
	{"DEV_NOT_FOUND", "Device not found"},
	{"DEV_NOT_CONNECTED", "Device not connected or connection lost"},
	{"DEAD_DEV", "Device no longer responding"},
	{"BAD_BUFFER_SIZE", "Buffer too small for operation"},
	{"BAD_BUFFER", "Invalid buffer"},
	{"BAD_MEM_TYPE", "Invalid memory type"},
	{"BAD_MEM_REGION", "Invalid memory region"},
	{"BAD_RANGE", "Invalid range"},
	{"BAD_AI_CHAN", "Invalid analog input channel specified"},
	{"BAD_INPUT_MODE", "Invalid input mode specified"},
	{"ALREADY_ACTIVE", "A background process is already in progress"},
	{"BAD_TRIG_TYPE", "Invalid trigger type specified"},
	{"OVERRUN", "FIFO overrun, data was not transferred from device fast enough"},
	{"UNDERRUN", "FIFO underrun, data was not transferred to device fast enough"},
	{"TIMEDOUT", "Operation timed out"},
	{"BAD_OPTION", "Invalid option specified"},
	{"BAD_RATE", "Invalid sampling rate specified"},
	{"BAD_BURSTIO_COUNT", "Sample count cannot be greater than FIFO size for BURSTIO scans"},
	{"CONFIG_NOT_SUPPORTED", "Configuration not supported"},
	{"BAD_CONFIG_VAL", "Invalid configuration value"},
	{"BAD_AI_CHAN_TYPE", "Invalid analog input channel type specified"},
	{"ADC_OVERRUN", "ADC overrun occurred"},
	{"BAD_TC_TYPE", "Invalid thermocouple type specified"},
	{"BAD_UNIT", "Invalid unit specified"},
	{"BAD_QUEUE_SIZE", "Invalid queue size"},
	{"BAD_CONFIG_ITEM", "Invalid config item specified"},
	{"BAD_INFO_ITEM", "Invalid info item specified"},
	{"BAD_FLAG", "Invalid flag specified"},
	{"BAD_SAMPLE_COUNT", "Invalid sample count specified"},
	{"INTERNAL", "Internal error"},
	{"BAD_COUPLING_MODE", "Invalid coupling mode"},
	{"BAD_SENSOR_SENSITIVITY", "Invalid sensor sensitivity"},
	{"BAD_IEPE_MODE", "Invalid IEPE mode"},
	{"BAD_AI_CHAN_QUEUE", "Invalid channel queue specified"},
	{"BAD_AI_GAIN_QUEUE", "Invalid gain queue specified"},
	{"BAD_AI_MODE_QUEUE", "Invalid mode queue specified"},
	{"FPGA_FILE_NOT_FOUND", "FPGA file not found"},
	{"UNABLE_TO_READ_FPGA_FILE", "Unable to read FPGA file"},
	{"NO_FPGA", "FPGA not loaded"},
	{"BAD_ARG", "Invalid argument"},
	{"MIN_SLOPE_VAL_REACHED", "Minimum slope value reached"},
	{"MAX_SLOPE_VAL_REACHED", "Maximum slope value reached"},
	{"MIN_OFFSET_VAL_REACHED", "Minimum offset value reached"},
	{"MAX_OFFSET_VAL_REACHED", "Maximum offset value reached"},
	{"BAD_PORT_TYPE", "Invalid port type specified"},
	{"WRONG_DIG_CONFIG", "Digital I/O is configured incorrectly"},
	{"BAD_BIT_NUM", "Invalid bit number"},
	{"BAD_PORT_VAL", "Invalid port value specified"},
	{"BAD_RETRIG_COUNT", "Invalid re-trigger count"},
	{"BAD_AO_CHAN", "Invalid analog output channel specified"},
	{"BAD_DA_VAL", "Invalid D/A output value specified"},
	{"BAD_TMR", "Invalid timer specified"},
	{"BAD_FREQUENCY", "Invalid frequency specified"},
	{"BAD_DUTY_CYCLE", "Invalid duty cycle specified"},
	{"BAD_INITIAL_DELAY", "Invalid initial delay specified"},
	{"BAD_CTR", "Invalid counter specified"},
	{"BAD_CTR_VAL", "Invalid counter value specified"},
	{"BAD_DAQI_CHAN_TYPE", "Invalid DAQ input channel type specified"},
	{"BAD_NUM_CHANS", "Invalid number of channels specified"},
	{"BAD_CTR_REG", "Invalid counter register specified"},
	{"BAD_CTR_MEASURE_TYPE", "Invalid counter measurement type specified"},
	{"BAD_CTR_MEASURE_MODE", "Invalid counter measurement mode specified"},
	{"BAD_DEBOUNCE_TIME", "Invalid debounce time specified"},
	{"BAD_DEBOUNCE_MODE", "Invalid debounce mode specified"},
	{"BAD_EDGE_DETECTION", "Invalid edge detection mode specified"},
	{"BAD_TICK_SIZE", "Invalid tick size specified"},
	{"BAD_DAQO_CHAN_TYPE", "Invalid DAQ output channel type specified"},
	{"NO_CONNECTION_ESTABLISHED", "No connection established"},
	{"BAD_EVENT_TYPE", "Invalid event type specified"},
	{"EVENT_ALREADY_ENABLED", "An event handler has already been enabled for this event type"},
	{"BAD_EVENT_SIZE", "Invalid event count specified"},
	{"BAD_CALLBACK_FUCNTION", "Invalid callback function specified"},
	{"BAD_MEM_ADDRESS", "Invalid memory address"},
	{"MEM_ACCESS_DENIED", "Memory access denied"},
	{"DEV_UNAVAILABLE", "Device is not available at time of request"},
	{"BAD_RETRIG_TRIG_TYPE", "Re-trigger option is not supported for the specified trigger type"},
	{"BAD_DEV_VER", "This function cannot be used with this version of the device"},
	{"BAD_DIG_OPERATION", "This digital operation is not supported on the specified port"},
	{"BAD_PORT_INDEX", "Invalid digital port index specified"},
	{"OPEN_CONNECTION", "Temperature input has open connection"},
	{"DEV_NOT_READY", "Device is not ready to send data"},
	{"PACER_OVERRUN", "Pacer overrun, external clock rate too fast"},
	{"BAD_TRIG_CHANNEL", "Invalid trigger channel specified"},
	{"BAD_TRIG_LEVEL", "Invalid trigger level specified"},
	{"BAD_CHAN_ORDER", "Invalid channel order"},
	{"TEMP_OUT_OF_RANGE", "Temperature input is out of range"},
	{"TRIG_THRESHOLD_OUT_OF_RANGE", "Trigger threshold is out of range"},
	{"INCOMPATIBLE_FIRMWARE", "Incompatible firmware version, firmware update required"},
	{"BAD_NET_IFC", "Specified network interface is not available or disconnected"},
	{"BAD_NET_HOST", "Invalid host specified"},
	{"BAD_NET_PORT", "Invalid port specified"},
	{"NET_IFC_UNAVAILABLE", "Network interface used to obtain the device descriptor not available or disconnected"},
	{"NET_CONNECTION_FAILED", "Network connection failed"},
	{"BAD_CONNECTION_CODE", "Invalid connection code"},
	{"CONNECTION_CODE_IGNORED", "Connection code ignored"},
	{"NET_DEV_IN_USE", "Network device already in use"},
	{"BAD_NET_FRAME", "Invalid network frame"},
	{"NET_TIMEOUT", "Network device did not respond within expected time"},
	{"DATA_SOCKET_CONNECTION_FAILED", "Data socket connection failed"},
	{"PORT_USED_FOR_ALARM", "One or more bits on the specified port are used for alarm"},
	{"BIT_USED_FOR_ALARM", "The specified bit is used for alarm"},
	{"CMR_EXCEEDED", "Common - mode voltage range exceeded"},
	{"NET_BUFFER_OVERRUN", "Network buffer overrun, data was not transferred from buffer fast enough"},
	{"BAD_NET_BUFFER", "Invalid network buffer"},
};
const int num_errors = (int)(sizeof errors / sizeof errors[0]);

/* The Range enum: names for the configuration and the log, limits for
 * validating and scaling values. */
const struct range ranges[] = {
	{1, "BIP60VOLTS", -60, 60},        {2, "BIP30VOLTS", -30, 30},
	{3, "BIP15VOLTS", -15, 15},        {4, "BIP20VOLTS", -20, 20},
	{5, "BIP10VOLTS", -10, 10},        {6, "BIP5VOLTS", -5, 5},
	{7, "BIP4VOLTS", -4, 4},           {8, "BIP2PT5VOLTS", -2.5, 2.5},
	{9, "BIP2VOLTS", -2, 2},           {10, "BIP1PT25VOLTS", -1.25, 1.25},
	{11, "BIP1VOLTS", -1, 1},          {12, "BIPPT625VOLTS", -0.625, 0.625},
	{13, "BIPPT5VOLTS", -0.5, 0.5},    {14, "BIPPT25VOLTS", -0.25, 0.25},
	{15, "BIPPT125VOLTS", -0.125, 0.125}, {16, "BIPPT2VOLTS", -0.2, 0.2},
	{17, "BIPPT1VOLTS", -0.1, 0.1},    {18, "BIPPT078VOLTS", -0.078, 0.078},
	{19, "BIPPT05VOLTS", -0.05, 0.05}, {20, "BIPPT01VOLTS", -0.01, 0.01},
	{21, "BIPPT005VOLTS", -0.005, 0.005}, {22, "BIP3VOLTS", -3, 3},
	{23, "BIPPT312VOLTS", -0.312, 0.312}, {24, "BIPPT156VOLTS", -0.156, 0.156},
	{1001, "UNI60VOLTS", 0, 60},       {1002, "UNI30VOLTS", 0, 30},
	{1003, "UNI15VOLTS", 0, 15},       {1004, "UNI20VOLTS", 0, 20},
	{1005, "UNI10VOLTS", 0, 10},       {1006, "UNI5VOLTS", 0, 5},
	{1007, "UNI4VOLTS", 0, 4},         {1008, "UNI2PT5VOLTS", 0, 2.5},
	{1009, "UNI2VOLTS", 0, 2},         {1010, "UNI1PT25VOLTS", 0, 1.25},
	{1011, "UNI1VOLTS", 0, 1},         {1012, "UNIPT625VOLTS", 0, 0.625},
	{1013, "UNIPT5VOLTS", 0, 0.5},     {1014, "UNIPT25VOLTS", 0, 0.25},
	{1015, "UNIPT125VOLTS", 0, 0.125}, {1016, "UNIPT2VOLTS", 0, 0.2},
	{1017, "UNIPT1VOLTS", 0, 0.1},     {1018, "UNIPT078VOLTS", 0, 0.078},
	{1019, "UNIPT05VOLTS", 0, 0.05},   {1020, "UNIPT01VOLTS", 0, 0.01},
	{1021, "UNIPT005VOLTS", 0, 0.005}, {2000, "MA0TO20", 0, 20},
};
const int num_ranges = (int)(sizeof ranges / sizeof ranges[0]);

const struct range *find_range(int code)
{
	int i;

	for (i = 0; i < num_ranges; i++)
		if (ranges[i].code == code)
			return &ranges[i];
	return NULL;
}

const char *range_name(int code, char buf[16])
{
	const struct range *r = find_range(code);

	if (r)
		return r->name;
	snprintf(buf, 16, "%d", code);
	return buf;
}

int ulGetErrMsg(unsigned int code, char *msg)
{
	int rc;

	lock();
	rc = injected("ulGetErrMsg", NULL);
	if (!rc && !msg)
		rc = ERR_BAD_BUFFER;
	if (!rc)
		snprintf(msg, ERR_MSG_LEN, "%s",
			 code < (unsigned int)num_errors ? errors[code].msg : "Error has no text");
	return unlock(rc);
}
