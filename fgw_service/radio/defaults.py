"""Every ns-3 default the radio model relies on, in one place, each with its source.

The values are those of ns-3 3.44 (the version the project's reference harness runs) for an
802.11n ad-hoc link on 2.4 GHz channel 1. Each constant names the ns-3 attribute or source file
it comes from, so that a user comparing with ns-3 can check it. Units are SI unless the name
says dB/dBm.
"""

from __future__ import annotations

# --- Physical constants --------------------------------------------------------------------
#: Speed of light used by ns-3's FriisPropagationLossModel (propagation-loss-model.cc), m/s.
SPEED_OF_LIGHT_M_S = 299_792_458.0
#: Boltzmann constant as written in ns-3's InterferenceHelper::CalculateNoiseInterferenceW
#: (interference-helper.cc: ``BOLTZMANN = 1.3803e-23``), J/K.
BOLTZMANN_J_K = 1.3803e-23
#: Noise temperature of that same computation (``BOLTZMANN * 290 * bandwidth``), K.
NOISE_TEMPERATURE_K = 290.0

# --- Propagation (FriisPropagationLossModel, src/propagation/model/propagation-loss-model.cc) --
#: ``FriisPropagationLossModel::Frequency``: the loss is computed at this frequency whatever the
#: channel's, Hz.
FRIIS_FREQUENCY_HZ = 5.15e9
#: ``FriisPropagationLossModel::SystemLoss`` (dimensionless, 1 = no loss).
FRIIS_SYSTEM_LOSS = 1.0
#: ``FriisPropagationLossModel::MinLoss``: the loss is never below this, so P_rx <= P_tx, dB.
FRIIS_MIN_LOSS_DB = 0.0

# --- PHY (YansWifiPhy / WifiPhy attributes, wifi-phy.cc) ----------------------------------------
#: ``WifiPhy::TxPowerStart`` / ``TxPowerEnd`` default, dBm (40 mW).
TX_POWER_DBM = 16.0206
#: ``WifiPhy::TxGain`` and ``WifiPhy::RxGain``, dB.
TX_GAIN_DB = 0.0
RX_GAIN_DB = 0.0
#: ``WifiPhy::RxNoiseFigure``, dB.
RX_NOISE_FIGURE_DB = 7.0
#: ``WifiPhy::ChannelSettings`` default for 802.11n at 2.4 GHz: channel 1, 2412 MHz, 20 MHz.
CHANNEL_NUMBER = 1
CHANNEL_FREQUENCY_HZ = 2.412e9
CHANNEL_WIDTH_HZ = 20e6
#: ``HtConfiguration::ShortGuardIntervalSupported`` is false: 800 ns guard interval, s.
GUARD_INTERVAL_S = 800e-9
#: ``WifiPhy::MaxSupportedTxSpatialStreams`` / ``Antennas``: one spatial stream.
SPATIAL_STREAMS = 1

# --- Preamble detection (ThresholdPreambleDetectionModel, threshold-preamble-detection-model.cc)
#: ``ThresholdPreambleDetectionModel::Threshold``: preamble detected if SNR >= this, dB.
PREAMBLE_DETECTION_THRESHOLD_DB = 4.0
#: ``ThresholdPreambleDetectionModel::MinimumRssi``: PPDUs received below this are dropped, dBm.
PREAMBLE_MIN_RSSI_DBM = -82.0

# --- Error model (table-based-error-rate-model.cc) -----------------------------------------------
#: ``TableBasedErrorRateModel::SizeThreshold``: frames of at least this size use the 1458-byte
#: table, smaller frames the 32-byte table, bytes.
TABLE_SIZE_THRESHOLD_BYTES = 400
#: ``SNR_PRECISION``: the SNR is rounded to this many decimals of a dB before the table lookup.
TABLE_SNR_DECIMALS = 2
#: ``TABLED_BASED_ERROR_MODEL_PRECISION``: a PER below this is taken as 0.
TABLE_PER_FLOOR = 1e-5

# --- HT PPDU timing (ht-phy.cc, ofdm-phy.cc, wifi-phy-common.cc) --------------------------------
#: HT-mixed preamble: L-STF 8 + L-LTF 8 + L-SIG 4 + HT-SIG 8 + HT-STF 4 us, then 4 us per HT-LTF.
HT_MF_PREAMBLE_FIXED_S = 32e-6
HT_LTF_S = 4e-6
#: OFDM SERVICE field (16 bits) and BCC tail (6 bits per encoder), bits.
SERVICE_BITS = 16
TAIL_BITS = 6
#: ``OfdmPhy::GetSignalExtension``: 6 us after every ERP-OFDM/HT PPDU in the 2.4 GHz band, s.
SIGNAL_EXTENSION_2_4GHZ_S = 6e-6
#: ``GetPpduMaxTime(WIFI_PREAMBLE_HT_MF)``: 5484 us. QosFrameExchangeManager::
#: IsWithinSizeAndTimeLimits refuses to grow an A-MPDU past it, which limits the A-MPDU at low
#: MCS far below 65535 bytes, s.
HT_PPDU_MAX_DURATION_S = 5484e-6
#: Non-HT (ERP-OFDM) preamble 16 us + SIGNAL 4 us, s; symbol 4 us.
NON_HT_PREAMBLE_S = 20e-6
OFDM_SYMBOL_S = 4e-6

# --- MAC (wifi-mac.cc, qos-txop.cc, adhoc-wifi-mac.cc, wifi-mac-queue.cc) ------------------------
#: Slot of an ad-hoc (non-ERP, non-short-slot) MAC at 2.4 GHz; an AP/STA pair uses 9 us, s.
SLOT_S = 20e-6
#: ``WifiPhy::Sifs`` for 2.4 GHz OFDM/HT, s.
SIFS_S = 10e-6
#: EDCA best-effort: AIFSN 3, CWmin 15, CWmax 1023, TXOP limit 0 (WifiMac::ConfigureDcf).
BE_AIFSN = 3
BE_CW_MIN = 15
BE_CW_MAX = 1023
#: ``WifiMac::BE_MaxAmpduSize``: 65535 bytes (with Block Ack).
MAX_AMPDU_BYTES = 65535
#: HT Block Ack window (BlockAckAgreement buffer size for HT): 64 MPDUs.
BLOCK_ACK_WINDOW_MPDUS = 64
#: ``WifiMac::FrameRetryLimit``: 7.
FRAME_RETRY_LIMIT = 7
#: Failed BlockAckReqs after which one is given up: 0, never. A BlockAckReq is a control
#: frame, whose retry count ns-3 3.44 never increments
#: (``WifiRemoteStationManager::DoIncrementRetryCountOnTxFailure``); it is repeated while an
#: MPDU in flight is unexpired (``BlockAckManager::NeedBarRetransmission``) and sent again
#: before any data while data are queued (``AddToSendBarIfDataQueuedList``).
BAR_RETRY_LIMIT = 0
#: ``WifiMacQueue::MaxSize``: 500 packets.
MAC_QUEUE_PACKETS = 500
#: ``WifiMacQueue::MaxDelay``: MPDUs queued longer are dropped (wifi-mac-queue.cc), s.
MAC_QUEUE_MAX_DELAY_S = 0.5
#: QoS Data MAC header 26 bytes + FCS 4 bytes; A-MPDU subframe delimiter 4 bytes, subframes
#: padded to a multiple of 4 bytes (mpdu-aggregator.cc).
MAC_HEADER_QOS_BYTES = 26
FCS_BYTES = 4
AMPDU_DELIMITER_BYTES = 4
#: LLC/SNAP header added by WifiNetDevice, bytes.
LLC_SNAP_BYTES = 8
#: IPv4 header 20 bytes, UDP header 8 bytes.
IPV4_HEADER_BYTES = 20
UDP_HEADER_BYTES = 8
#: Control frames: Ack 14 bytes, BlockAckReq (compressed) 24 bytes, BlockAck (compressed) 32 bytes.
ACK_BYTES = 14
BLOCK_ACK_REQ_BYTES = 24
BLOCK_ACK_BYTES = 32
#: Mandatory ERP-OFDM rates that ns-3 puts in the basic rate set of an ad-hoc 802.11n device at
#: 2.4 GHz (WifiRemoteStationManager::AddAllSupportedModes adds every mandatory mode): control
#: responses use the highest one not above the data rate (GetControlAnswerMode), bit/s.
#: (The mandatory DSSS rates 1/2/5.5/11 Mbit/s are also basic; the highest eligible OFDM
#: rate wins for HT data at 6.5 Mbit/s and above.)
BASIC_OFDM_RATES_BPS = (6e6, 12e6, 24e6)
#: The Block Ack agreement's set-up (``LinkParams.addba_setup``): ADDBA Request and Response are
#: management frames of a 24-byte header, a 9-byte Action body (category, action, dialog token,
#: parameter set, timeout, starting sequence / status) and the FCS (MgtAddBaRequestHeader,
#: MgtAddBaResponseHeader), bytes.
ADDBA_FRAME_BYTES = 37
#: Management frames go at the lowest basic rate (WifiRemoteStationManager::GetDataTxVector:
#: ``GetBasicMode(0)``), DSSS 1 Mbit/s at 2.4 GHz, with the long PLCP preamble and header
#: (192 us); their Acks at the same rate. (In ns-3's log an ADDBA Request and its Ack take
#: 808 us: 488 + 10 + 304 us and the propagation delays.)
DSSS_RATE_BPS = 1e6
DSSS_LONG_PLCP_S = 192e-6

# --- Rate control (minstrel-ht-wifi-manager.cc attributes) ---------------------------------------
#: ``UpdateStatistics``: 50 ms.
MINSTREL_UPDATE_INTERVAL_S = 0.050
#: ``EWMA``: 75 (percent weight of the old value).
MINSTREL_EWMA_LEVEL = 75
#: ``SampleColumn``: 10.
MINSTREL_SAMPLE_COLUMNS = 10
#: ``PacketLength``: frame length used for the per-rate transmission time, bytes.
MINSTREL_PACKET_LENGTH_BYTES = 1200

# --- Traffic (the paper's load; ns-3 OnOff/UDP application of the reference harness) ------------
OFFERED_LOAD_MBPS = 70.0
PACKET_BYTES = 1400
